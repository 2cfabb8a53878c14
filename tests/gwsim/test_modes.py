"""Tests of gwsim.modes against the closed-form SH dispersion relation (Rose 2014, ch. 9)."""

from __future__ import annotations

import numpy as np
import pytest

from gwsim import modes

D = 0.010
CT = 3200.0


def test_mode_order_parses_and_rejects() -> None:
    """Mode names: exact spelling SH<n>."""
    assert modes.mode_order("SH0") == 0
    assert modes.mode_order("SH12") == 12
    for bad in ("sh1", "SH", "SH01", "S0", "SH-1", "A0"):
        with pytest.raises(ValueError):
            modes.mode_order(bad)


def test_cutoff_closed_form() -> None:
    """f_c = n c_T / (2 d): 160 kHz for SH1 in 10 mm steel (c_T 3200 m/s)."""
    assert modes.cutoff_frequency(1, D, CT) == pytest.approx(160e3)
    assert modes.cutoff_frequency(3, D, CT) == pytest.approx(480e3)


def test_sh0_non_dispersive() -> None:
    """SH0: c_p = c_g = c_T at every frequency (closed form)."""
    f = np.linspace(1e3, 1e6, 301)
    np.testing.assert_allclose(modes.group_velocity(0, f, D, CT), CT)
    np.testing.assert_allclose(modes.phase_velocity(0, f, D, CT), CT)
    np.testing.assert_allclose(modes.wavenumber(0, 2 * np.pi * f, D, CT), 2 * np.pi * f / CT)


def test_sh1_group_velocity_closed_form_and_numerical_derivative() -> None:
    """SH1 group velocity: closed form c_T sqrt(1-(f_c/f)^2), and d omega / dk of k_1(omega)
    by central differences (independent of the closed form); c_p c_g = c_T^2."""
    f = np.linspace(165e3, 400e3, 200)
    cg = modes.group_velocity(1, f, D, CT)
    np.testing.assert_allclose(cg, CT * np.sqrt(1 - (160e3 / f) ** 2), rtol=1e-12)
    h = 1.0
    w = 2 * np.pi * f
    dk = modes.wavenumber(1, w + h, D, CT) - modes.wavenumber(1, w - h, D, CT)
    np.testing.assert_allclose(2 * h / dk, cg, rtol=1e-6)
    np.testing.assert_allclose(cg * modes.phase_velocity(1, f, D, CT), CT**2, rtol=1e-12)
    # 205 kHz: c_g ~ 2000 m/s (the paper's SH1 weld echo at ~200 us over 2 x 0.2 m)
    assert float(modes.group_velocity(1, 205e3, D, CT)) == pytest.approx(2000.0, rel=0.01)


def test_below_cutoff() -> None:
    """Below cut-off: k = 0, not propagating, NaN velocities, zero transduction."""
    w = 2 * np.pi * np.array([100e3, 159e3, 160e3, 161e3])
    assert list(modes.propagating(1, w, D, CT)) == [False, False, False, True]
    k = modes.wavenumber(1, w, D, CT)
    assert np.all(k[:3] == 0.0) and k[3] > 0
    assert np.isnan(modes.group_velocity(1, 150e3, D, CT))
    assert np.isnan(modes.phase_velocity(1, 150e3, D, CT))
    assert np.all(modes.transduction_factor(1, w[:3], D, CT) == 0.0)


def test_wavenumber_odd_in_omega() -> None:
    """k(-omega) = -k(omega) (Hermitian symmetry of real signals)."""
    w = 2 * np.pi * np.linspace(170e3, 300e3, 11)
    np.testing.assert_allclose(modes.wavenumber(1, -w, D, CT), -modes.wavenumber(1, w, D, CT))


def test_phase_matched_frequency_published_values() -> None:
    """Paper section 2.1/4.1 and docs/physics.md, section 2: 25 mm period in 10 mm steel:
    SH0 at 128 kHz,
    SH1 at ~205 kHz; check 2 pi / k_n(f) = lambda at the returned f."""
    f0 = modes.phase_matched_frequency(0, 0.025, D, CT)
    f1 = modes.phase_matched_frequency(1, 0.025, D, CT)
    assert f0 == pytest.approx(128e3)
    assert f1 == pytest.approx(205e3, abs=1e3)
    for n, f in ((0, f0), (1, f1), (2, modes.phase_matched_frequency(2, 0.02, D, CT))):
        lam = 0.025 if n < 2 else 0.02
        assert 2 * np.pi / modes.wavenumber(n, 2 * np.pi * f, D, CT) == pytest.approx(lam)


def test_transduction_factor_normal_mode_expansion() -> None:
    """Auld vol. 2 ch. 10: pulse-echo transduction of a surface force ~ u(s)^2/(k int u^2 dz);
    u_n = cos(n pi z/d) so int u^2 = d (n=0), d/2 (n>0); evaluate the integral numerically
    (trapezoid over z) and compare the ratio to SH0 with the closed form."""
    w = 2 * np.pi * np.linspace(170e3, 400e3, 7)
    z = np.linspace(0.0, D, 20001)
    for n in (1, 2):
        prop = modes.propagating(n, w, D, CT)
        i_n = np.trapezoid(np.cos(n * np.pi * z / D) ** 2, z)
        i_0 = np.trapezoid(np.ones_like(z), z)
        k_n = modes.wavenumber(n, w, D, CT)
        k_0 = w / CT
        with np.errstate(divide="ignore"):
            expect = np.where(prop, (1 / (k_n * i_n)) / (1 / (k_0 * i_0)), 0.0)
        np.testing.assert_allclose(modes.transduction_factor(n, w, D, CT), expect, rtol=1e-6)
    np.testing.assert_array_equal(modes.transduction_factor(0, w, D, CT), 1.0)
