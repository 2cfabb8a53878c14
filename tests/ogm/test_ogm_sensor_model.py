"""The corrected inverse sensor model, clamping, the grid convention, and the compiled
kernel against the slow NumPy reference (tests/ogm/reference_model.py)."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference_model import reference_map

from ogm.grid import GridSpec, probability
from ogm.mapping import Cones, apply_cones_to_grid
from ogm.params import MappingParams
from ogm.sensor_model import FREE, OCCUPIED, UNKNOWN, inverse_sensor_model

# Kernel vs reference, log-odds. For beta <= 22.5 deg the kernel computes free increments
# in float32 (Cephes atanf, relative error ~2e-7; r and the increment in float32), i.e.
# ~1e-7 per update, accumulated over the <= ~100 updates a cell gets here; wider cones use
# float64 (Cephes atan) and agree to float32 ulps (2.4e-7). Which cells are updated is
# decided in float64 and must agree exactly.
KERNEL_TOL = 1e-5


# Hand-computed cells: beta 0.2 rad, z_max 3 m, alpha 0.01 m, sigma 0.1 rad,
# l_occ 0.85, l_free 0.4. (r m, phi rad, echo ranges m, state, increment)
MODEL = dict(beta=0.2, z_max=3.0, alpha=0.01, sigma=0.1, l_occ=0.85, l_free=0.4)
TABLE = [
    # free: -0.4 * ((3 - 0.5) / 3 + (0.2 - 0) / 0.2) / 2 = -0.4 * 1.833333 / 2
    (0.5, 0.0, [1.0, 1.5], FREE, -0.3666667),
    # free: -0.4 * (0.833333 + 0.5) / 2
    (0.5, 0.1, [1.0, 1.5], FREE, -0.2666667),
    # |phi| > beta: unknown
    (0.5, 0.25, [1.0, 1.5], UNKNOWN, 0.0),
    # occupied on the axis: l_occ
    (1.0, 0.0, [1.0, 1.5], OCCUPIED, 0.85),
    # occupied, phi = sigma: 0.85 * exp(-0.5)
    (1.004, 0.1, [1.0, 1.5], OCCUPIED, 0.5155511),
    # between the echoes: unknown (the far echo adds no free sweep)
    (1.2, 0.0, [1.0, 1.5], UNKNOWN, 0.0),
    # second echo's band: 0.85 * exp(-0.05^2 / 0.02)
    (1.5, 0.05, [1.0, 1.5], OCCUPIED, 0.7501224),
    # just beyond the first band (|r - z| = 6 mm > 5 mm): unknown
    (1.006, 0.0, [1.0, 1.5], UNKNOWN, 0.0),
    # cone edge, just before the band: -0.4 * ((3 - 0.994) / 3 + 0) / 2
    (0.994, -0.2, [1.0, 1.5], FREE, -0.1337333),
    # no echo: free up to z_max: -0.4 * (0.1 / 3 + 1) / 2
    (2.9, 0.0, [], FREE, -0.2066667),
    (3.1, 0.0, [], UNKNOWN, 0.0),
    # an echo beyond z_max counts as no echo: -0.4 * (1 / 3 + 1) / 2
    (2.0, 0.0, [3.5], FREE, -0.2666667),
    (3.5, 0.0, [3.5], UNKNOWN, 0.0),
]


def test_no_echo_range_limits_the_free_sweep():
    inc, state = inverse_sensor_model(
        np.array([0.2, 0.4]), np.zeros(2), [], no_echo_range=0.3, **MODEL
    )
    assert state.tolist() == [FREE, UNKNOWN]
    assert inc[0] == pytest.approx(-0.4 * ((3 - 0.2) / 3 + 1) / 2)


@pytest.mark.parametrize(("r", "phi", "ranges", "state", "inc"), TABLE)
def test_model_against_hand_table(r, phi, ranges, state, inc):
    got_inc, got_state = inverse_sensor_model(np.array([r]), np.array([phi]), ranges, **MODEL)
    assert got_state[0] == state
    assert got_inc[0] == pytest.approx(inc, abs=1e-6)


def _params(**kw):
    """The free rule without shadowing (docs/mapping.md, section 2) unless ``shadowing=True``
    is given."""
    base = dict(beta=0.2, sigma=0.1, z_max=3.0, alpha=0.01, shadowing=False)
    base.update(kw)
    return MappingParams(**base)


def _run(grid, cones, params):
    lo = grid.zeros(params.l0)
    n = apply_cones_to_grid(lo, grid, cones, params)
    return lo, n


def test_beam_direction_is_subtracted_once():
    """A cell on the axis of a cone pointing at 1 rad is in the cone (the printed
    Algorithm 2 subtracts theta twice and would leave it unknown)."""
    grid = GridSpec((0.0, 0.0), 0.01, (100, 100))
    th = 1.0
    cones = Cones(np.array([0.05]), np.array([0.05]), np.array([th]), np.array([[0.6]]))
    lo, _ = _run(grid, cones, _params())
    r, c = grid.world_to_index(0.05 + 0.6 * math.cos(th), 0.05 + 0.6 * math.sin(th))
    assert lo[r, c] == pytest.approx(0.85, abs=0.05)
    r, c = grid.world_to_index(0.05 + 0.3 * math.cos(th), 0.05 + 0.3 * math.sin(th))
    assert lo[r, c] < -0.2
    r, c = grid.world_to_index(0.05 + 0.3 * math.cos(th + 0.5), 0.05 + 0.3 * math.sin(th + 0.5))
    assert lo[r, c] == 0.0


def test_clamping_bounds():
    """Repeated hits saturate at OctoMap's bounds: l in [-2, 3.5], p 0.1192 and 0.971."""
    grid = GridSpec((0.0, 0.0), 0.01, (60, 120))
    k = 40
    cones = Cones(np.full(k, 0.05), np.full(k, 0.3), np.zeros(k), np.full((k, 1), 1.0))
    lo, _ = _run(grid, cones, _params())
    assert lo.max() == np.float32(3.5) and lo.min() == np.float32(-2.0)
    assert probability(np.float32(3.5)) == pytest.approx(0.971, abs=1e-3)
    assert probability(np.float32(-2.0)) == pytest.approx(0.1192, abs=1e-4)


def _random_cones(rng, n, beta, z_max):
    cones = []
    for _ in range(n):
        k = int(rng.integers(0, 3))
        zs = sorted(rng.uniform(0.02, 0.7, k).tolist())
        cones.append((rng.uniform(-0.2, 0.7), rng.uniform(-0.2, 0.6), rng.uniform(-4, 4), zs))
    ez = np.full((n, 2), np.inf)
    for i, (_, _, _, zs) in enumerate(cones):
        zz = [z for z in zs if z < z_max]
        ez[i, : len(zz)] = zz
    arr = np.array([c[:3] for c in cones])
    return cones, Cones(arr[:, 0], arr[:, 1], arr[:, 2], ez)


@pytest.mark.parametrize(
    ("seed", "beta_deg", "no_echo"),
    [(0, 6.0, None), (1, 12.0, None), (2, 25.0, 0.3), (3, 40.0, None)],
)
def test_kernel_matches_reference_on_random_cones(seed, beta_deg, no_echo):
    rng = np.random.default_rng(seed)
    beta = math.radians(beta_deg)
    p = _params(
        beta=beta, sigma=beta / 2, z_max=0.5, alpha=0.02, l_occ=0.9, l_free=0.5,
        no_echo_range=no_echo,
    )  # fmt: skip
    grid = GridSpec((-0.1, -0.05), 0.004, (150, 190))
    cones_list, cones = _random_cones(rng, 80, beta, p.z_max)
    ref, n_ref = reference_map(
        grid, cones_list, beta=beta, z_max=p.z_max, alpha=p.alpha, sigma=beta / 2,
        l_occ=p.l_occ, l_free=p.l_free, l0=p.l0, lmin=p.clamp_min, lmax=p.clamp_max,
        no_echo_range=no_echo,
    )  # fmt: skip
    lo, n = _run(grid, cones, p)
    assert n == n_ref
    assert np.abs(lo - ref).max() <= KERNEL_TOL
    assert np.array_equal(lo != 0, ref != 0)


def test_kernel_is_bit_identical_for_any_thread_count():
    rng = np.random.default_rng(9)
    p = _params(beta=0.25, sigma=0.12, z_max=0.6, alpha=0.01)
    grid = GridSpec((-0.1, -0.05), 0.002, (300, 380))
    _, cones = _random_cones(rng, 200, p.beta, p.z_max)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one, _ = _run(grid, cones, p)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many, _ = _run(grid, cones, p)
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(one.view(np.uint32), many.view(np.uint32))


@settings(max_examples=200, deadline=None)
@given(
    x0=st.floats(-10, 10),
    y0=st.floats(-10, 10),
    res=st.floats(1e-4, 0.5),
    row=st.integers(0, 4999),
    col=st.integers(0, 4999),
    fx=st.floats(0.01, 0.99),
    fy=st.floats(0.01, 0.99),
)
def test_gridspec_round_trip(x0, y0, res, row, col, fx, fy):
    g = GridSpec((x0, y0), res, (5000, 5000))
    x, y = g.index_to_world(row, col)
    assert g.world_to_index(x, y) == (row, col)
    # any point of a cell maps back to that cell
    px, py = x0 + (col + fx) * res, y0 + (row + fy) * res
    assert g.world_to_index(px, py) == (row, col)
    assert g.contains(row, col)


def test_gridspec_origin_is_lower_left_corner():
    g = GridSpec((1.0, 2.0), 0.5, (3, 4))
    assert g.index_to_world(0, 0) == (1.25, 2.25)
    assert g.extent == (1.0, 2.0, 3.0, 3.5)
    assert g.world_to_index(2.9, 3.4) == (2, 3)
    assert not g.contains(3, 0)
