"""Tests of gwsim.transducer (PPM EMAT array factor and directivity, docs/physics.md, section 2)."""

from __future__ import annotations

import numpy as np
import pytest

from gwsim import modes, transducer

LAM, P, W = 0.025, 6, 0.030
D, CT = 0.010, 3200.0


def _brute_af(k: np.ndarray, lam: float, p: int) -> np.ndarray:
    """Slow, obviously correct: explicit sum over the 2P point forces at pitch lam/2."""
    x = (np.arange(2 * p) - (2 * p - 1) / 2) * lam / 2
    sign = (-1.0) ** np.arange(2 * p)
    return (sign * np.exp(-1j * np.outer(k, x))).sum(axis=1) / (2 * p)


@pytest.mark.parametrize("p", [1, 3, 6, 7])
def test_array_factor_vs_brute_force(p: int) -> None:
    """Closed form == brute-force sum, including exactly at the grating peaks."""
    k = np.r_[np.linspace(-2000, 2000, 4001), [2 * np.pi / LAM, -2 * np.pi / LAM, 0.0]]
    np.testing.assert_allclose(transducer.array_factor(k, LAM, p), _brute_af(k, LAM, p), atol=1e-11)


def test_array_factor_peak_at_phase_match() -> None:
    """|AF| peaks (= 1) at k = 2 pi / lambda (brute force on a dense grid); AF(0) = 0."""
    k = np.linspace(1, 2 * np.pi / LAM * 1.9, 20001)
    mag = np.abs(_brute_af(k, LAM, P))
    assert k[np.argmax(mag)] == pytest.approx(2 * np.pi / LAM, rel=1e-3)
    assert abs(transducer.array_factor(2 * np.pi / LAM, LAM, P)) == pytest.approx(1.0)
    assert abs(transducer.array_factor(0.0, LAM, P)) < 1e-12


def test_first_null_closed_form() -> None:
    """|AF| = |sin(P delta lam/2)/(2P sin(delta lam/4))|, delta = k - 2pi/lam, so the first
    nulls are at delta = +-2 pi/(P lam); on axis k = 2pi/lam the directivity null is at
    cos(phi) = 1 - 1/P."""
    k0 = 2 * np.pi / LAM
    for dk in (2 * np.pi / (P * LAM), -2 * np.pi / (P * LAM)):
        assert abs(transducer.array_factor(k0 + dk, LAM, P)) < 1e-12
    phi_null = np.arccos(1 - 1 / P)
    d = transducer.directivity(phi_null, k0, wavelength=LAM, periods=P, aperture=W)
    assert abs(d) < 1e-12
    # main lobe is monotone up to there
    phi = np.linspace(0, phi_null, 200)
    mag = np.abs(transducer.directivity(phi, k0, wavelength=LAM, periods=P, aperture=W))
    assert np.all(np.diff(mag) < 0)


def test_aperture_null() -> None:
    """Aperture factor sinc(k W sin phi / 2) vanishes at sin phi = 2 pi / (k W)."""
    k = 2 * np.pi / LAM
    phi = np.arcsin(2 * np.pi / (k * W))
    assert abs(transducer.directivity(phi, k, wavelength=LAM, periods=P, aperture=W)) < 1e-12


def test_bidirectional_and_broadcast() -> None:
    """D(phi + pi) = D(phi) (both cos and AF(k cos) change sign); D(-phi) = D(phi);
    phi (n,1) against k (m,) broadcasts to (n, m)."""
    phi = np.linspace(-np.pi, np.pi, 37)[:, None]
    k = np.linspace(100, 400, 5)
    d = transducer.directivity(phi, k, wavelength=LAM, periods=P, aperture=W)
    assert d.shape == (37, 5)
    d_pi = transducer.directivity(phi + np.pi, k, wavelength=LAM, periods=P, aperture=W)
    np.testing.assert_allclose(d_pi, d, atol=1e-12)
    d_neg = transducer.directivity(-phi, k, wavelength=LAM, periods=P, aperture=W)
    np.testing.assert_allclose(d_neg, d, atol=1e-12)


def test_directivity_vs_brute_force_sources() -> None:
    """Outside truth: far-field sum over 2P line sources, each a row of point forces across
    the aperture (numerical integral over y), with polarisation cos(phi)."""
    k = 260.0
    phi = np.linspace(-1.2, 1.2, 41)
    x = (np.arange(2 * P) - (2 * P - 1) / 2) * LAM / 2
    y = (np.arange(400) + 0.5) / 400 * W - W / 2
    sign = (-1.0) ** np.arange(2 * P)
    path = np.cos(phi)[:, None, None] * x[None, :, None] + np.sin(phi)[:, None, None] * y
    brute = np.cos(phi) * (sign[None, :, None] * np.exp(-1j * k * path)).mean(axis=2).sum(1)
    brute /= 2 * P
    d = transducer.directivity(phi, k, wavelength=LAM, periods=P, aperture=W)
    np.testing.assert_allclose(d, brute, atol=1e-4)


@pytest.mark.parametrize("lam,w", [(0.025, 0.030), (0.022, 0.022)])
def test_beta_vs_sampled_pattern(lam: float, w: float) -> None:
    """beta from root finding equals the -3 dB crossing of the brute-force pattern
    |AF_brute(k cos phi) cos phi sinc|^2 sampled at 1e-5 rad."""
    k = 2 * np.pi / lam
    beta = transducer.pulse_echo_beta(wavelength=lam, periods=P, aperture=w, k=k)
    phi = np.arange(0, 0.6, 1e-5)
    mag = np.abs(np.cos(phi) * np.sinc(k * w * np.sin(phi) / (2 * np.pi)))
    mag = mag * np.abs(_brute_af(k * np.cos(phi), lam, P))
    level = 20 * np.log10(mag**2 / mag[0] ** 2)
    assert beta == pytest.approx(phi[np.argmax(level <= -3.0)], abs=2e-5)
    assert np.degrees(beta) == pytest.approx(12.6 if lam == 0.025 else 13.8, abs=0.1)


def test_ppm_phase_matching_sh0_sh1() -> None:
    """Issue 3: a 25 mm period in 10 mm steel (c_T 3200) excites SH0 best at 128 kHz (within
    2 kHz) and SH1 at ~205 kHz (closed form 204.9 kHz), maximising |AF(k_n(f))| x
    transduction over f. For SH1 the search starts at 175 kHz: right above the 160 kHz
    cut-off the transduction factor ~ 1/k_n and AF ~ k_n lambda/4 give a sub-kHz-wide
    cut-off resonance (zero group velocity, it does not carry a propagating echo)."""
    f = np.arange(100e3, 300e3, 50.0)
    w = 2 * np.pi * f
    best = []
    for n, f_min in ((0, 100e3), (1, 175e3)):
        k = modes.wavenumber(n, w, D, CT)
        score = np.abs(transducer.array_factor(k, LAM, P)) * modes.transduction_factor(n, w, D, CT)
        sel = f >= f_min
        best.append(f[sel][np.argmax(score[sel])])
        if n == 1:
            assert f[np.argmax(np.abs(transducer.array_factor(k, LAM, P)))] == pytest.approx(
                204.9e3, abs=100.0
            )
    assert best[0] == pytest.approx(128e3, abs=2e3)
    assert best[1] == pytest.approx(205e3, abs=2e3)
