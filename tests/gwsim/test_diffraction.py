"""Tests of gwsim.diffraction (UTD, Kouyoumjian & Pathak 1974, Neumann faces)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import fresnel

from gwsim import diffraction


def _fresnel_plus(w: np.ndarray) -> np.ndarray:
    """(e^{j pi/4}/sqrt(pi)) int_{-inf}^{w} e^{-j tau^2} d tau (-> 1 for w -> +inf)."""
    t = np.sqrt(2 / np.pi) * w
    s, c = fresnel(t)
    integral = np.sqrt(np.pi / 2) * ((0.5 + c) - 1j * (0.5 + s))
    return np.exp(1j * np.pi / 4) / np.sqrt(np.pi) * integral


def _sommerfeld_half_plane(k: float, rho: np.ndarray, phi: np.ndarray, phi0: float) -> np.ndarray:
    """Exact solution (Sommerfeld 1896; e.g. Born & Wolf, Principles of Optics, sec. 11.5,
    in the exp(+j omega t) convention) for a plane wave exp(j k rho cos(phi - phi0)) on a
    rigid (Neumann) half-plane along phi = 0 = 2 pi: u = U(phi - phi0) + U(phi + phi0),
    U(psi) = exp(j k rho cos psi) Fr(sqrt(2 k rho) cos(psi/2))."""

    def big_u(psi: np.ndarray) -> np.ndarray:
        return np.exp(1j * k * rho * np.cos(psi)) * _fresnel_plus(
            np.sqrt(2 * k * rho) * np.cos(psi / 2)
        )

    return big_u(phi - phi0) + big_u(phi + phi0)


def _go_wedge(k, rho, phi, phi0, n):
    """Geometrical optics of a plane wave at a Neumann wedge (incident + 0-face and n-face
    images), with weight 1/2 exactly on a boundary."""

    def lit(dist):
        return np.where(dist == np.pi, 0.5, (dist < np.pi).astype(float))

    u = lit(np.abs(phi - phi0)) * np.exp(1j * k * rho * np.cos(phi - phi0))
    u += lit(phi + phi0) * np.exp(1j * k * rho * np.cos(phi + phi0))
    img = 2 * n * np.pi - phi0
    u += lit(np.abs(phi - img)) * np.exp(1j * k * rho * np.cos(phi - img))
    return u


def test_transition_function_limits() -> None:
    """F(X) -> 1 for large X; F(X) ~ sqrt(pi X) e^{j(pi/4 + X)} for small X (K&P eq. 28)."""
    assert complex(diffraction.transition_function(1e4)) == pytest.approx(1.0, abs=1e-4)
    x = 1e-6
    ref = np.sqrt(np.pi * x) * np.exp(1j * (np.pi / 4 + x))
    assert complex(diffraction.transition_function(x)) == pytest.approx(ref, rel=1e-2)
    big = diffraction.transition_function(np.array([9e5, 2e6]))
    np.testing.assert_allclose(big, 1.0, atol=1e-6)


@pytest.mark.parametrize("phi0", [np.radians(50.0), np.radians(120.0)])
def test_half_plane_vs_sommerfeld(phi0: float) -> None:
    """n = 2, plane-wave incidence: GO + UTD equals the exact Sommerfeld solution to
    O((k rho)^-3/2), including next to the shadow and reflection boundaries."""
    k = 2 * np.pi / 0.025
    rho = np.array([0.2, 0.5])[:, None]
    phi = np.radians(
        np.r_[np.linspace(2.5, 357.5, 72), np.degrees([np.pi - phi0, np.pi + phi0]) + 0.3]
    )[None, :]
    exact = _sommerfeld_half_plane(k, rho, phi, phi0)
    d = diffraction.wedge_diffraction(phi0, phi, 2.0, k, np.inf, rho)
    utd = _go_wedge(k, rho, phi, phi0, 2.0) + d * np.exp(-1j * k * rho) / np.sqrt(rho)
    assert np.max(np.abs(utd - exact)) < 2e-3


def test_wedge_continuity_across_boundaries() -> None:
    """n = 1.5 (90-degree corner): GO + diffracted is continuous across the incident shadow
    boundary and the reflection boundary, although each part jumps."""
    k, rho, phi0, n = 250.0, 0.3, np.radians(60.0), 1.5
    for bound in (phi0 + np.pi, np.pi - phi0):
        eps = 1e-6
        phi = np.array([bound - eps, bound + eps])
        go = _go_wedge(k, rho, phi, phi0, n)
        d = diffraction.wedge_diffraction(phi0, phi, n, k, np.inf, rho)
        tot = go + d * np.exp(-1j * k * rho) / np.sqrt(rho)
        assert abs(go[0] - go[1]) > 0.9  # GO jumps by one unit-amplitude wave
        assert abs(tot[0] - tot[1]) < 1e-3
        # and on the boundary itself (GO weight 1/2, mean diffracted term)
        mid = _go_wedge(k, rho, np.array([bound]), phi0, n)
        dm = diffraction.wedge_diffraction(phi0, bound, n, k, np.inf, rho)
        tm = mid + dm * np.exp(-1j * k * rho) / np.sqrt(rho)
        assert abs(tm[0] - tot[0]) < 1e-3


def test_cylindrical_incidence_and_reciprocity() -> None:
    """Reciprocity of the wedge (swap source and observer: D(phi', phi, r', r) =
    D(phi, phi', r, r')), and r_in -> inf tends to plane-wave incidence."""
    args = dict(wedge_n=1.5, k=250.0)
    d1 = diffraction.wedge_diffraction(0.5, 3.0, r_in=0.4, r_out=0.7, **args)
    d2 = diffraction.wedge_diffraction(3.0, 0.5, r_in=0.7, r_out=0.4, **args)
    assert complex(d1) == pytest.approx(complex(d2), rel=1e-12)
    far = diffraction.wedge_diffraction(0.5, 3.0, r_in=1e9, r_out=0.7, **args)
    pw = diffraction.wedge_diffraction(0.5, 3.0, r_in=np.inf, r_out=0.7, **args)
    assert complex(far) == pytest.approx(complex(pw), rel=1e-6)


def _wedge_series(k: float, rho: float, phi: float, phi0: float, n: float) -> complex:
    """Exact total field of a plane wave exp(j k rho cos(phi - phi0)) on a Neumann wedge
    with faces at 0 and n pi: the eigenfunction series (e.g. Bowman, Senior & Uslenghi,
    *Electromagnetic and Acoustic Scattering by Simple Shapes*, 1969, ch. 6)
    ``u = (2/n) sum_m eps_m j^nu J_nu(k rho) cos(nu phi0) cos(nu phi)``, nu = m/n,
    eps_0 = 1, eps_m = 2 (for n = 1: incident + reflected wave; for n = 2 the Sommerfeld
    solution above)."""
    from scipy.special import jv

    m = np.arange(int(3 * k * rho) + 60)
    nu = m / n
    eps = np.where(m == 0, 1.0, 2.0)
    return complex(
        (2 / n) * np.sum(eps * (1j**nu) * jv(nu, k * rho) * np.cos(nu * phi0) * np.cos(nu * phi))
    )


@pytest.mark.parametrize(
    ("phi0_deg", "phi_deg"), [(135.0, 135.0), (60.0, 60.0), (30.0, 200.0), (60.0, 170.0)]
)
def test_90_degree_wedge_vs_eigenfunction_series(phi0_deg: float, phi_deg: float) -> None:
    """n = 1.5 (hole corner, re-entrant plate corner): exact series minus GO equals the UTD
    diffracted field to 2 % at k rho = 30 and 75, backscatter along the bisector
    included (issue 7: the 6-10 dB the full wave finds above the ray model at such corners
    is not an error of the scalar Neumann UTD)."""
    n, k = 1.5, 250.0
    phi0, phi = np.radians(phi0_deg), np.radians(phi_deg)
    for kr in (30.0, 75.0):
        rho = kr / k
        exact = _wedge_series(k, rho, phi, phi0, n)
        go = complex(_go_wedge(k, np.array(rho), np.array(phi), phi0, n))
        d = complex(diffraction.wedge_diffraction(phi0, phi, n, k, np.inf, rho))
        utd = d * np.exp(-1j * k * rho) / np.sqrt(rho)
        assert abs((exact - go) - utd) < 0.02 * abs(utd)
