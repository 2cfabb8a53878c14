"""Tests of gwsim.reflection (free plate edge, docs/physics.md, section 4)."""

from __future__ import annotations

import numpy as np
import pytest

from gwsim import reflection

NU = 0.29


def _brute_free_edge(theta: float, nu: float) -> tuple[complex, complex]:
    """Outside truth: solve the two traction-free conditions sigma_xx = sigma_xy = 0 at the
    edge x = 0 directly for plane-stress elasticity (lambda* = 2 lambda mu/(lambda + 2 mu),
    i.e. c_S0^2 = lambda* + 2 mu with mu = rho = c_T = omega = 1), with plane waves
    exp(i(t - k.r)): incident S toward +x, reflected S and S0 toward -x. Displacement
    polarisations: incident (-sin, cos), reflected S (sin, cos) (so normal incidence is
    the same direction, u_y), S0 along its wave vector, unit amplitude."""
    a = np.sqrt(2 / (1 - nu))
    lam = a**2 - 2.0
    p = np.sin(theta)
    c = np.cos(theta)
    kpx = np.sqrt(complex(1 / a**2 - p**2))
    if kpx.imag > 0:
        kpx = -kpx  # evanescent into x < 0: exp(i kpx x) must decay as x -> -inf
    if abs(kpx.imag) > 0:
        kpx = complex(0.0, -abs(kpx.imag))

    def traction(k: np.ndarray, d: np.ndarray) -> np.ndarray:
        g = -1j * np.outer(d, k)  # g[j, l] = du_j/dx_l
        sxx = (lam + 2) * g[0, 0] + lam * g[1, 1]
        sxy = g[0, 1] + g[1, 0]
        return np.array([sxx, sxy])

    t_inc = traction(np.array([c, p]), np.array([-p, c]))
    t_rs = traction(np.array([-c, p]), np.array([p, c]))
    kp = np.array([-kpx, p])
    t_rp = traction(kp, kp * a)
    sol = np.linalg.solve(np.column_stack([t_rs, t_rp]), -t_inc)
    return complex(sol[0]), complex(sol[1])


def test_s0_velocity_published() -> None:
    """c_S0 = c_T sqrt(2/(1-nu)) ~ 5370 m/s for c_T 3200 m/s, nu 0.29 (docs/physics.md,
    section 4)."""
    assert reflection.s0_velocity(3200.0, NU) == pytest.approx(5370.76, abs=0.01)


def test_free_edge_against_direct_boundary_solve() -> None:
    """R_ss (complex, including the phase beyond critical) and |R_sp| equal the direct
    solution of the plane-stress boundary conditions."""
    for deg in (0.0, 5.0, 17.0, 28.0, 33.0, 36.3, 37.0, 45.0, 60.0, 80.0):
        th = np.radians(deg)
        rss, rsp = _brute_free_edge(th, NU)
        assert complex(reflection.free_edge_sh0(th, NU)) == pytest.approx(rss, abs=1e-12)
        assert abs(complex(reflection.free_edge_sh0_to_s0(th, NU))) == pytest.approx(
            abs(rsp), abs=1e-12
        )


def test_free_edge_landmarks() -> None:
    """Issue 3: |R| = 1 at 0 deg (R = +1 by our sign convention), ~0 near 28 deg,
    |R| = 1 beyond the critical angle asin(c_T/c_S0) = 36.57 deg, with a phase."""
    assert complex(reflection.free_edge_sh0(0.0, NU)) == pytest.approx(1.0)
    zero = reflection.free_edge_zero_angle(NU)
    assert np.degrees(zero) == pytest.approx(28.864, abs=1e-3)
    assert abs(complex(reflection.free_edge_sh0(zero, NU))) < 1e-10
    assert abs(complex(reflection.free_edge_sh0(np.radians(28.0), NU))) < 0.05
    crit = reflection.free_edge_critical_angle(NU)
    assert np.degrees(crit) == pytest.approx(np.degrees(np.arcsin(3200 / 5370.76)), abs=1e-3)
    beyond = np.radians(np.linspace(37.0, 89.0, 30))
    r = reflection.free_edge_sh0(beyond, NU)
    np.testing.assert_allclose(np.abs(r), 1.0, atol=1e-12)
    assert np.ptp(np.angle(r)) > 1.0  # a real phase shift, not just +-1


def test_energy_balance() -> None:
    """|R_ss|^2 + |R_sp|^2 (c_S0 cos i)/(c_T cos j) = 1 (energy flux normal to the edge)."""
    th = np.radians(np.linspace(0.0, 89.0, 400))
    np.testing.assert_allclose(reflection.free_edge_energy_balance(th, NU), 1.0, atol=1e-12)


def test_shn_free_edge() -> None:
    """SH0 delegates to the plane-stress formula; SHn>0: R = +1 (exact at normal incidence:
    sigma_xy = mu du_y/dx vanishes for u_inc + u_ref with R = +1; conversion to Lamb modes
    at oblique incidence is a documented limit)."""
    th = np.radians(np.linspace(0, 80, 9))
    np.testing.assert_array_equal(
        reflection.free_edge_shn(0, th, NU), reflection.free_edge_sh0(th, NU)
    )
    np.testing.assert_array_equal(reflection.free_edge_shn(1, th, NU), 1.0 + 0j)
    with pytest.raises(ValueError):
        reflection.free_edge_shn(-1, th, NU)
