"""Near-field PPM EMAT coupling (gwsim.transducer.pair_terms, leg_pair_terms,
direct_coupling) against outside truths.

- Far field: the closed-form PPM directivity ``D = cos(phi) sinc(k W sin(phi)/2)
  AF(k cos(phi))`` (itself checked against brute-force point sums in test_transducer.py).
- Near field: the exact 2D line-source Green's function ``H0^(2)(k r)`` (scipy.special,
  e.g. Morse & Feshbach 1953 sec. 7.2) summed by brute force over points sampling every
  line force of both footprints, with the transverse-force / transverse-receiver S-wave
  polarisation ``(d.u_tx)(d.u_rx)`` of in-plane elasticity.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import hankel2

from gwsim.transducer import (
    direct_coupling,
    directivity,
    force_positions,
    leg_pair_terms,
    pair_terms,
    pair_transfer,
)

KW = {"wavelength": 0.025, "periods": 6, "aperture": 0.030}
K = np.linspace(180.0, 330.0, 7)  # rad/m: 92-168 kHz for SH0 in steel (3200 m/s)


def _far(a_tx: float, a_rx: float, length: float) -> np.ndarray:
    d = directivity(a_tx, K, **KW) * directivity(a_rx, K, **KW)
    return np.asarray(d * np.exp(-1j * K * length) / np.sqrt(length))


@pytest.mark.parametrize("reflections", [0, 1, 2, 3])
def test_pairs_tend_to_far_field_directivity(reflections: int) -> None:
    """At 2 km the pair sum is (-1)^(n+1) D_tx D_rx exp(-ikL)/sqrt(L) to 1e-3."""
    rng = np.random.default_rng(reflections)
    for a_tx, a_rx in rng.uniform(-np.pi, np.pi, (4, 2)):
        h = pair_transfer(pair_terms(2000.0, a_tx, a_rx, reflections, **KW), K, 0.03)[0]
        ff = (-1.0) ** (reflections + 1) * _far(a_tx, a_rx, 2000.0)
        scale = np.abs(directivity(0.0, K, **KW)) ** 2 / np.sqrt(2000.0)
        assert np.max(np.abs(h - ff) / scale) < 1e-3


def test_legs_tend_to_far_field_directivity() -> None:
    rng = np.random.default_rng(7)
    for a_tx, a_rx in rng.uniform(-np.pi, np.pi, (4, 2)):
        h = pair_transfer(leg_pair_terms(1000.0, a_tx, 1500.0, a_rx, **KW), K, 0.03)[0]
        ff = directivity(a_tx, K, **KW) * directivity(a_rx, K, **KW)
        ff = ff * np.exp(-1j * K * 2500.0) / np.sqrt(1000.0 * 1500.0)
        scale = np.abs(directivity(0.0, K, **KW)) ** 2 / np.sqrt(1.5e6)
        assert np.max(np.abs(h - ff) / scale) < 1e-3


def _points(center: np.ndarray, u: np.ndarray, n_ap: int) -> tuple[np.ndarray, np.ndarray]:
    """Sample points (n, 2) and signs/weights (n,) of a PPM footprint with axis u."""
    v = np.array([-u[1], u[0]])
    xm = force_positions(KW["wavelength"], KW["periods"])
    ys = (np.arange(n_ap) + 0.5) / n_ap * KW["aperture"] - KW["aperture"] / 2
    pts, w = [], []
    for m, x in enumerate(xm):
        for y in ys:
            pts.append(center + x * u + y * v)
            w.append((-1.0) ** m / (xm.size * n_ap))
    return np.array(pts), np.array(w)


def _brute(
    src: np.ndarray, u_src: np.ndarray, rx: np.ndarray, u_rx: np.ndarray, n_ap: int
) -> np.ndarray:
    """Sum over point pairs of (d.u_s)(d.u_r) sqrt(pi k/2) e^{-i pi/4} H0^(2)(k r)."""
    ps, ws = _points(src, u_src, n_ap)
    pr, wr = _points(rx, u_rx, n_ap)
    d = pr[:, None, :] - ps[None, :, :]
    r = np.hypot(d[..., 0], d[..., 1])
    dh = d / r[..., None]
    w = wr[:, None] * ws[None, :] * (dh @ u_src) * (dh @ u_rx)
    return np.array(
        [np.sum(w * hankel2(0, k * r)) * np.sqrt(np.pi * k / 2) * np.exp(-0.25j * np.pi) for k in K]
    )


def test_direct_coupling_vs_brute_force_green_function() -> None:
    """The footprint-to-footprint sum (grouped by equal offsets) equals the plain double
    sum over all point pairs, for the paper's receivers beside the generator."""
    u = np.array([1.0, 0.0])
    for off in ((0.025, 0.04), (-0.025, 0.04), (0.0, 0.05)):
        got = direct_coupling(K, off, **KW, points=8)
        ref = _brute(np.zeros(2), u, np.asarray(off, float), u, 8)
        assert np.max(np.abs(got - ref)) < 1e-9 * np.max(np.abs(ref))


def test_direct_coupling_tends_to_far_field() -> None:
    off = (120.0, 90.0)
    a = float(np.arctan2(off[1], off[0]))
    got = direct_coupling(K, off, **KW)
    ff = -_far(a, a + np.pi, float(np.hypot(*off)))
    scale = np.abs(directivity(0.0, K, **KW)) ** 2 / np.sqrt(150.0)
    assert np.max(np.abs(got - ff) / scale) < 5e-3


@pytest.mark.parametrize("rx", [(0.025, 0.04), (-0.025, 0.04), (0.0, 0.0)])
def test_edge_echo_pairs_vs_exact_green_function_at_0p2_m(rx: tuple[float, float]) -> None:
    """Echo of a straight edge 0.2 m ahead (mirror x -> 0.4 - x, one reflection): the
    line-centre pair sum with aperture sinc and Fresnel terms vs the exact H0 sum over
    31 points per line (1 mm), within 2 % of the echo and 2 degrees over the band."""
    rxa = np.asarray(rx, float)
    img = np.array([0.4, 0.0])  # image of the generator at the origin
    v = rxa - img
    length = float(np.hypot(*v))
    dep = float(np.arctan2(v[1], -v[0]))  # toward the edge, mirrored
    arr = float(np.pi - dep)  # travel direction of the reflected ray at the receiver
    h = pair_transfer(pair_terms(length, dep, arr + np.pi, 1, **KW), K, 0.03)[0]
    ref = _brute(img, np.array([-1.0, 0.0]), rxa, np.array([1.0, 0.0]), 31)
    # the mirror turns the force direction over: the image force is -rot90(u_image)
    ref = -ref
    assert np.max(np.abs(h - ref)) < 0.02 * np.max(np.abs(ref))
    assert np.max(np.abs(np.angle(h / ref))) < np.deg2rad(2.0)
