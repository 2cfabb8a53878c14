"""Tests of gwsim.conversion (SH0 -> S0 -> SH0 paths between two free edges, issue 7).

Outside truths: a direct solve of the traction-free conditions of plane-stress elasticity
(coefficients, with explicit polarisations), energy flux conservation and reciprocity;
brute-force minimisation of the travel time over the two segments (Fermat) and Snell's
law from the points themselves; a brute-force ray tube of neighbouring rays, traced by
Snell's law and scored by the energy flux of the plane-wave energy coefficients.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from gwsim import conversion, reflection
from gwsim.paths import PathGeometry, trace_paths

NU = 0.29
A = reflection.s0_velocity(1.0, NU)  # c_S0 / c_T


def _rot90(v: np.ndarray) -> np.ndarray:
    return np.array([-v[1], v[0]])


def _traction(k: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(sigma_xx, sigma_xy) of the plane wave d exp(i(t - k.r)), mu = rho = c_T = omega = 1."""
    lam = A**2 - 2.0
    g = -1j * np.outer(d, k)
    return np.array([(lam + 2) * g[0, 0] + lam * g[1, 1], g[0, 1] + g[1, 0]])


def _solve_sh(p: float) -> tuple[complex, complex]:
    """Edge x = 0, plate x < 0; incident SH0 toward +x with signed sin(theta) = p.
    Returns (SH0 reflected, S0) amplitudes: SH0 along rot90(d), S0 along d."""
    c = np.sqrt(1 - p * p)
    d_in = np.array([c, p])
    d_rs = np.array([-c, p])
    kp = np.array([-np.sqrt(1 / A**2 - p * p), p])
    m = np.column_stack([_traction(d_rs, _rot90(d_rs)), _traction(kp, kp * A)])
    sol = np.linalg.solve(m, -_traction(d_in, _rot90(d_in)))
    return complex(sol[0]), complex(sol[1])


def _solve_s0(q: float) -> tuple[complex, complex]:
    """As :func:`_solve_sh` for an incident S0 ray with signed sin(i) = q.
    Returns (SH0 converted, S0 reflected)."""
    ci = np.sqrt(1 - q * q)
    p = q / A
    k_in = np.array([ci, q]) / A
    k_rp = np.array([-ci, q]) / A
    d_rs = np.array([-np.sqrt(1 - p * p), p])
    m = np.column_stack([_traction(d_rs, _rot90(d_rs)), _traction(k_rp, k_rp * A)])
    sol = np.linalg.solve(m, -_traction(k_in, k_in * A))
    return complex(sol[0]), complex(sol[1])


# ---- coefficients ------------------------------------------------------------------------
@pytest.mark.parametrize("deg", [-36.0, -28.0, -10.0, 3.0, 17.0, 28.9, 33.0, 36.4])
def test_sh0_to_s0_against_boundary_solve(deg: float) -> None:
    p = np.sin(np.radians(deg))
    rss, rsp = _solve_sh(p)
    assert float(conversion.sh0_to_s0(p, A)) == pytest.approx(rsp.real, abs=1e-12)
    assert abs(rsp.imag) < 1e-12
    # the magnitude of gwsim.reflection's SV->P, and its SH0->SH0 in the transverse sign
    assert abs(float(conversion.sh0_to_s0(p, A))) == pytest.approx(
        abs(complex(reflection.free_edge_sh0_to_s0(np.radians(deg), NU))), abs=1e-12
    )
    assert rss == pytest.approx(-complex(reflection.free_edge_sh0(np.radians(deg), NU)), abs=1e-12)


@pytest.mark.parametrize("deg", [-80.0, -50.0, -20.0, 5.0, 30.0, 52.0, 70.0, 88.0])
def test_s0_to_sh0_against_boundary_solve(deg: float) -> None:
    q = np.sin(np.radians(deg))
    rps, _ = _solve_s0(q)
    assert float(conversion.s0_to_sh0(q, A)) == pytest.approx(rps.real, abs=1e-12)


def test_energy_conservation_both_conversions() -> None:
    """SH0 incidence: |R_ss|^2 + |R_sp|^2 (c_S0 cos i)/(c_T cos theta) = 1; S0 incidence:
    |R_pp|^2 + |R_ps|^2 (c_T cos theta)/(c_S0 cos i) = 1 (R_pp from the boundary solve)."""
    for th in np.radians(np.linspace(-36.5, 36.5, 41)):
        p = np.sin(th)
        cos_i = np.sqrt(1 - (A * p) ** 2)
        rss = abs(complex(reflection.free_edge_sh0(th, NU)))
        rsp = float(conversion.sh0_to_s0(p, A))
        assert rss**2 + rsp**2 * A * cos_i / np.cos(th) == pytest.approx(1.0, abs=1e-12)
    for i in np.radians(np.linspace(-89.0, 89.0, 41)):
        q = np.sin(i)
        cos_t = np.sqrt(1 - (q / A) ** 2)
        _, rpp = _solve_s0(q)
        rps = float(conversion.s0_to_sh0(q, A))
        assert abs(rpp) ** 2 + rps**2 * cos_t / (A * np.cos(i)) == pytest.approx(1.0, abs=1e-12)


def test_reciprocity() -> None:
    """Energy-normalised SH0->S0 and S0->SH0 coefficients are equal in magnitude (Aki &
    Richards sec. 5.2.5); with our polarisations R_ps / R_sp = -a cos(i) / cos(theta)."""
    for th in np.radians(np.linspace(-36.0, 36.0, 25)):
        p = np.sin(th)
        q = A * p
        cos_i = np.sqrt(1 - q * q)
        rsp = float(conversion.sh0_to_s0(p, A))
        rps = float(conversion.s0_to_sh0(q, A))
        norm_sp = rsp * np.sqrt(A * cos_i / np.cos(th))
        norm_ps = rps * np.sqrt(np.cos(th) / (A * cos_i))
        assert abs(norm_sp) == pytest.approx(abs(norm_ps), abs=1e-12)
        assert rps == pytest.approx(-A * cos_i / np.cos(th) * rsp, abs=1e-12)
    with pytest.raises(ValueError):
        conversion.sh0_to_s0(0.7, A)  # beyond the critical angle


# ---- Fermat --------------------------------------------------------------------------------
def _travel(x: np.ndarray, s: np.ndarray, r: np.ndarray, ga: np.ndarray, gb: np.ndarray) -> float:
    p1 = ga[:2] + x[0] * (ga[2:] - ga[:2])
    p2 = gb[:2] + x[1] * (gb[2:] - gb[:2])
    return float(np.hypot(*(p1 - s)) + np.hypot(*(p2 - p1)) / A + np.hypot(*(r - p2)))  # c_T = 1


def _brute_fermat(s, r, ga, gb, lo=0.0, hi=1.0):
    """Global minimum of the travel time over (s, t) in [lo, hi]^2 (segment parameters;
    beyond [0, 1] on the lines): grid, then Nelder-Mead (T is convex)."""
    u = np.linspace(lo, hi, 121)
    best = min((_travel(np.array([x, y]), s, r, ga, gb), x, y) for x in u for y in u)
    res = minimize(
        _travel, np.array(best[1:]), args=(s, r, ga, gb), method="Nelder-Mead",
        options={"xatol": 1e-12, "fatol": 1e-15, "maxiter": 6000},
    )  # fmt: skip
    return res.x, res.fun


def _snell(s, p1, p2, r, ga, gb):
    """(sin th1 - sin i1 / a, sin i2 / a - sin th2) from the points (must vanish)."""
    ea = (ga[2:] - ga[:2]) / np.hypot(*(ga[2:] - ga[:2]))
    eb = (gb[2:] - gb[:2]) / np.hypot(*(gb[2:] - gb[:2]))

    def u(v):
        return v / np.hypot(*v)

    return (
        u(p1 - s) @ ea - (u(p2 - p1) @ ea) / A,
        (u(p2 - p1) @ eb) / A - u(r - p2) @ eb,
    )


def test_stationary_path_vs_brute_force_and_snell() -> None:
    """On the two edge lines: where the brute-force global minimum of the travel time has an
    S0 leg (a converted ray), stationary_path finds the same point and Snell's law holds at
    both; where the minimum is the crossing of the lines (no S0 leg), it reports no
    stationary point. Sources and receivers anywhere, near corners included."""
    rng = np.random.default_rng(7)
    box = np.array([[0.0, 0.0, 0.7, 0.0], [0.7, 0.0, 0.7, 0.5], [0.7, 0.5, 0.0, 0.5],
                    [0.0, 0.5, 0.0, 0.0]])  # fmt: skip
    found = degenerate = 0
    for k in range(60):
        if k % 3 == 0:  # near the top-right corner, the case where the lines cross close by
            s = rng.uniform([0.45, 0.25], [0.69, 0.49])
            r = s + rng.uniform(-0.08, 0.08, 2)
            ia, ib = (1, 2) if k % 2 else (2, 1)
        else:
            s = rng.uniform([0.05, 0.05], [0.65, 0.45])
            r = rng.uniform([0.05, 0.05], [0.65, 0.45])
            ia, ib = rng.choice(4, 2, replace=False)
        ga, gb = box[ia], box[ib]
        p1, p2, res = conversion.stationary_path(s, r, ga, gb, A)
        x, t_brute = _brute_fermat(s, r, ga, gb, -1.0, 2.0)
        q1 = ga[:2] + x[0] * (ga[2:] - ga[:2])
        q2 = gb[:2] + x[1] * (gb[2:] - gb[:2])
        if np.hypot(*(q2 - q1)) < 1e-4:  # minimum at the crossing of the lines
            degenerate += 1
            assert res > 1e-6
            continue
        found += 1
        assert res < 1e-9
        ua = (p1 - ga[:2]) @ (ga[2:] - ga[:2]) / np.sum((ga[2:] - ga[:2]) ** 2)
        ub = (p2 - gb[:2]) @ (gb[2:] - gb[:2]) / np.sum((gb[2:] - gb[:2]) ** 2)
        assert _travel(np.array([ua, ub]), s, r, ga, gb) == pytest.approx(t_brute, abs=1e-12)
        np.testing.assert_allclose([ua, ub], x, atol=2e-6)
        np.testing.assert_allclose(_snell(s, p1, p2, r, ga, gb), 0.0, atol=1e-10)
        ea = (ga[2:] - ga[:2]) / np.hypot(*(ga[2:] - ga[:2]))
        assert abs((p1 - s) @ ea) / np.hypot(*(p1 - s)) < 1 / A  # below critical at P1
    assert found >= 30 and degenerate >= 3


def test_no_converted_ray_beyond_critical() -> None:
    """S0 is generated only below the critical angle: the right edge is split at y = 0.9;
    seen from S = (0.5, 0.5) its upper piece (y in 0.9..1) is met at 38.7-45 deg, beyond
    the critical angle (36.6 deg), so no converted path starts there, although the
    stationary point on its *line* exists (lower down, below critical: Snell's law makes
    sin(theta1) = sin(i1) c_T/c_S0 < c_T/c_S0 at every stationary point)."""
    g = PathGeometry.from_polygon([(0, 0), (1, 0), (1, 0.9), (1, 1), (0, 1)])
    s = np.array([0.5, 0.5])
    r = np.array([0.52, 0.47])
    out = trace_paths(g, s, r[None, :], max_order=2, max_length=10.0, s0_ratio=A)[0]
    conv = [p for p in out if p.kind == "conversion"]
    assert conv
    assert not [p for p in conv if p.reflectors[0] == 2]
    assert [p for p in conv if p.reflectors[0] == 1]
    for p in conv:
        assert p.conversion is not None
        assert abs(A * p.conversion.p1) < 1.0  # S0 propagates at P1
    p1, _, res = conversion.stationary_path(s, r, g.segments[2], g.segments[3], A)
    assert res < 1e-9 and p1[1] < 0.9
    d = (p1 - s) / np.hypot(*(p1 - s))
    assert abs(d[1]) < 1 / A


def test_tracer_both_orders_and_validity() -> None:
    """In a rectangle both orders (a, b) and (b, a) are found between adjacent edges, the
    points lie on the segments and satisfy Snell; lengths are c_T x travel time."""
    g = PathGeometry.from_polygon([(0, 0), (0.7, 0), (0.7, 0.5), (0, 0.5)])
    s = np.array([0.30, 0.20])
    r = np.array([0.45, 0.32])
    out = trace_paths(g, s, r[None, :], max_order=2, max_length=10.0, s0_ratio=A)[0]
    conv = {p.reflectors: p for p in out if p.kind == "conversion"}
    assert (1, 2) in conv and (2, 1) in conv
    seg = g.segments
    for (ia, ib), p in conv.items():
        p1, p2, res = conversion.stationary_path(s, r, seg[ia], seg[ib], A)
        assert res < 1e-9
        l1, l2, l3 = np.hypot(*(p1 - s)), np.hypot(*(p2 - p1)), np.hypot(*(r - p2))
        assert p.length == pytest.approx(l1 + l2 / A + l3, abs=1e-12)
        c = p.conversion
        assert c is not None and p.diffraction is None
        np.testing.assert_allclose((c.l1, c.l2, c.l3), (l1, l2, l3), atol=1e-12)
        assert c.geometric_length == pytest.approx(l1 + l2 + l3, abs=1e-12)
        # the spreading the tracer records is the public formula's at its own angles
        assert c.spreading == conversion.spreading_length(c.l1, c.l2, c.l3, c.p1, c.q2, A)
        assert p.order == 2
    lengths = [p.length for p in out]
    assert lengths == sorted(lengths)
    # without s0_ratio: no converted path (default, backward compatible)
    plain = trace_paths(g, s, r[None, :], max_order=2, max_length=10.0)[0]
    assert not [p for p in plain if p.kind == "conversion"]
    assert len(plain) == len(out) - len(conv)
    # a converted path meets two edges: not below max_order 2
    first = trace_paths(g, s, r[None, :], max_order=1, max_length=10.0, s0_ratio=A)[0]
    assert not [p for p in first if p.kind == "conversion"]


# ---- spreading -----------------------------------------------------------------------------
def _shoot(s, psi, ga, gb):
    """Trace a ray from s at world angle psi: SH0 to line a, Snell (reflection side) to S0,
    to line b, Snell to SH0. Returns (P2, outgoing SH0 direction, p1, q2, P1)."""

    def hit(o, d, g):
        e = g[2:] - g[:2]
        m = np.column_stack([d, -e])
        t, _ = np.linalg.solve(m, g[:2] - o)
        return o + t * d

    def convert(d, g, ratio):
        e = (g[2:] - g[:2]) / np.hypot(*(g[2:] - g[:2]))
        n_in = _rot90(e)  # into the plate
        pt = (d @ e) * ratio
        return pt * e + np.sqrt(1 - pt * pt) * n_in, d @ e

    d1 = np.array([np.cos(psi), np.sin(psi)])
    p1_pt = hit(s, d1, ga)
    d2, p1 = convert(d1, ga, A)
    p2_pt = hit(p1_pt, d2, gb)
    d3, q2 = convert(d2, gb, 1 / A)
    return p2_pt, d3, p1, q2, p1_pt


@pytest.mark.parametrize(
    "s, r, ia, ib",
    [
        ((0.30, 0.20), (0.45, 0.32), 1, 2),
        ((0.30, 0.20), (0.45, 0.32), 2, 1),
        ((0.10, 0.40), (0.55, 0.05), 0, 2),
        ((0.20, 0.25), (0.25, 0.30), 1, 3),
    ],
)
def test_spreading_against_brute_force_ray_tube(s, r, ia, ib) -> None:
    """Amplitude |C| / sqrt(L_s) vs a ray tube: two rays 1e-6 rad either side of the
    Fermat ray, their separation W across the outgoing ray at the receiver, and the
    energy flux through the tube, ``A^2 W = e1 e2 dpsi`` (plane-wave energy coefficients
    e = |R|^2 c_out cos(out) / (c_in cos(in)); unit amplitude at unit distance)."""
    box = np.array([[0.0, 0.0, 0.7, 0.0], [0.7, 0.0, 0.7, 0.5], [0.7, 0.5, 0.0, 0.5],
                    [0.0, 0.5, 0.0, 0.0]])  # fmt: skip
    s, r = np.array(s), np.array(r)
    ga, gb = box[ia], box[ib]
    p1, p2, res = conversion.stationary_path(s, r, ga, gb, A)
    assert res < 1e-9
    psi = np.arctan2(*(p1 - s)[::-1])
    l1, l2, l3 = np.hypot(*(p1 - s)), np.hypot(*(p2 - p1)), np.hypot(*(r - p2))
    q_end, d3, sp1, sq2, _ = _shoot(s, psi, ga, gb)
    np.testing.assert_allclose(q_end, p2, atol=1e-9)  # the Fermat ray obeys Snell's law
    assert abs(d3[0] * (r - p2)[1] - d3[1] * (r - p2)[0]) < 1e-9
    h = 1e-6
    ends = []
    for dp in (-h, h):
        q, d, *_ = _shoot(s, psi + dp, ga, gb)
        # where this ray crosses the line through r normal to the central ray
        t = (r - q) @ d3 / (d @ d3)
        ends.append(q + t * d)
    w = np.hypot(*(ends[1] - ends[0]))
    cos_t1 = np.sqrt(1 - sp1**2)
    cos_i1 = np.sqrt(1 - (A * sp1) ** 2)
    cos_i2 = np.sqrt(1 - sq2**2)
    cos_t2 = np.sqrt(1 - (sq2 / A) ** 2)
    r1 = float(conversion.sh0_to_s0(sp1, A))
    r2 = float(conversion.s0_to_sh0(sq2, A))
    e1 = r1**2 * A * cos_i1 / cos_t1
    e2 = r2**2 * cos_t2 / (A * cos_i2)
    amp_tube = np.sqrt(e1 * e2 * 2 * h / w)
    ls = float(conversion.spreading_length(l1, l2, l3, sp1, sq2, A))
    assert amp_tube == pytest.approx(abs(r1 * r2) / np.sqrt(ls), rel=1e-5)
    assert float(conversion.conversion_coefficient(sp1, sq2, A)) == pytest.approx(r1 * r2)


def test_spreading_reduces_to_path_length_without_conversion() -> None:
    """a = 1 (no velocity change): L_s = l1 + l2 + l3, the 2D law of a straight path."""
    ls = conversion.spreading_length(0.3, 0.2, 0.4, 0.3, 0.3, 1.0)
    assert float(ls) == pytest.approx(0.9, abs=1e-15)


# ---- synthesis -----------------------------------------------------------------------------
def test_synthesis_pair_sum_against_per_force_rays() -> None:
    """The synthesised transfer of every converted path of the corner-28 validation case
    equals a brute-force sum over the 144 pairs of line forces, each pair with its own
    stationary path found on the plate's segments (world frame), coefficients, spreading,
    travel time and polarisation ``(u.d_dep)(u.d_arr)`` (aperture made negligible)."""
    import dataclasses

    from fullwave import cases
    from gwsim import transducer
    from gwsim.simulate import PoseSimulator

    s = cases.CASES["corner-28"].scenario()
    s = dataclasses.replace(s, transducer=dataclasses.replace(s.transducer, aperture=1e-6))
    sim = PoseSimulator(s)
    angle, paths = sim.trace(0, 0)
    syn = sim.synth
    mode = syn.ranging_mode
    t = s.transducer
    u = np.array([np.cos(angle), np.sin(angle)])
    xm = transducer.force_positions(t.wavelength, t.periods)
    sm = np.where(np.arange(xm.size) % 2 == 0, 1.0, -1.0)
    ids = list(sim.geometry.ids)
    _, g0, receivers = sim.sensors(0, 0)
    n_checked = 0
    for r, pr in enumerate(paths):
        rc = receivers[r]
        conv = [p for p in pr if p.kind == "conversion"]
        assert {(1, 2), (2, 1)} <= {p.reflectors for p in conv}  # both orders at the corner
        h = syn.path_transfer(mode, conv, angle) / (mode.gain * mode.green)[None, :]
        for j, p in enumerate(conv):
            ga = sim.geometry.segments[ids.index(p.reflectors[0])]
            gb = sim.geometry.segments[ids.index(p.reflectors[1])]
            ea = (ga[2:] - ga[:2]) / np.hypot(*(ga[2:] - ga[:2]))
            eb = (gb[2:] - gb[:2]) / np.hypot(*(gb[2:] - gb[:2]))
            want = np.zeros(len(mode.k), dtype=complex)
            for m in range(xm.size):
                for n in range(xm.size):
                    sp, rp = g0 + xm[m] * u, rc + xm[n] * u
                    p1, p2, res = conversion.stationary_path(sp, rp, ga, gb, A)
                    l1, l2, l3 = np.hypot(*(p1 - sp)), np.hypot(*(p2 - p1)), np.hypot(*(rp - p2))
                    d_dep, d_arr = (p1 - sp) / l1, (rp - p2) / l3
                    pp, qq = d_dep @ ea, ((p2 - p1) / l2) @ eb
                    if res > 1e-9 or abs(A * pp) >= 1.0:
                        continue
                    c = float(conversion.conversion_coefficient(pp, qq, A))
                    ls = float(conversion.spreading_length(l1, l2, l3, pp, qq, A))
                    want += (
                        sm[m] * sm[n] * (u @ d_dep) * (u @ d_arr) * c / np.sqrt(ls)
                        * np.exp(-1j * mode.k * (l1 + l2 / A + l3)) / xm.size**2
                    )  # fmt: skip
            assert np.abs(h[j] - want).max() <= 1e-6 * np.abs(want).max()
            n_checked += 1
    assert n_checked >= 8


def test_converted_paths_only_in_sh0() -> None:
    """SH1 does not convert to S0 (its conversion is to Lamb modes, not modelled): an SH0 +
    SH1 A-scan lists converted arrivals for SH0 only, and SH1's transfer ignores them."""
    import dataclasses

    from fullwave import cases
    from gwsim.simulate import PoseSimulator

    s = cases.CASES["corner-28"].scenario()
    s = dataclasses.replace(s, acquisition=dataclasses.replace(s.acquisition, modes=("SH0", "SH1")))
    sim = PoseSimulator(s)
    angle, paths = sim.trace(0, 0)
    _, rows = sim.synth.ascan(paths[0], angle)
    kinds = {(m, p.kind) for m, p, _, _ in rows}
    assert ("SH0", "conversion") in kinds and ("SH1", "conversion") not in kinds
    conv = [p for p in paths[0] if p.kind == "conversion"]
    sh1 = sim.synth.modes[1]
    assert not np.any(sim.synth.path_transfer(sh1, conv, angle))
