"""Reflector shadowing (docs/mapping.md, section 2): the free region of a cone stops at
cells that the data itself marks as reflectors; the compiled kernel against the NumPy
reference (tests/ogm/reference_model.py) and hand cases."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from reference_model import cone_model, reference_evidence, reference_map, shadowed

from ogm.grid import GridSpec
from ogm.mapping import Cones, apply_cones_to_grid, occupied_evidence, shadow_limits
from ogm.params import MappingParams
from ogm.sensor_model import FREE

# Same policy as test_ogm_sensor_model.py: log-odds within 1e-5 where both agree on
# which cells a cone updates. Where they may not: the kernel decides shadowing per ray
# bin (the bin's centre ray), the reference per cell (its own direction), both sampling
# every half cell, so a cell may differ where turning its direction by half a bin
# changes the reference's answer (the bin's ray is up to half a bin off: at most half a
# cell laterally when nk is not capped), or within SHADOW_BAND cells of the reference's
# boundary between free and shadowed cells (float32 limits, rounding of the samples).
KERNEL_TOL = 1e-5
SHADOW_BAND = 2


def _dilate(mask: np.ndarray, k: int) -> np.ndarray:
    out = mask.copy()
    pad = np.pad(mask, k)
    for i in range(2 * k + 1):
        for j in range(2 * k + 1):
            out |= pad[i : i + mask.shape[0], j : j + mask.shape[1]]
    return out


def _params(beta: float, **kw) -> MappingParams:
    base = dict(
        beta=beta, sigma=beta / 2, z_max=0.5, alpha=0.02, l_occ=0.9, l_free=0.5,
        shadowing=True, shadow_evidence=1.0,
    )  # fmt: skip
    base.update(kw)
    return MappingParams(**base)  # type: ignore[arg-type]


def _model(p: MappingParams) -> dict:
    return dict(
        beta=p.beta, z_max=p.z_max, alpha=p.alpha, sigma=p.sigma, l_occ=p.l_occ,
        l_free=p.l_free, no_echo_range=p.no_echo_range,
    )  # fmt: skip


def _random_evidence(rng, grid: GridSpec) -> np.ndarray:
    """A few thick random segments (3 cells, like the occupied bands of real echoes)
    with values in [0.3, 3] around the threshold 1.0, over a weak background."""
    xc, yc = grid.cell_centres()
    ev = rng.uniform(0.0, 0.4, grid.shape).astype(np.float32)
    x0, y0, x1, y1 = grid.extent
    for _ in range(6):
        ax, bx = rng.uniform(x0, x1, 2)
        ay, by = rng.uniform(y0, y1, 2)
        dx, dy = bx - ax, by - ay
        t = np.clip(((xc - ax) * dx + (yc - ay) * dy) / (dx * dx + dy * dy), 0, 1)
        d = np.hypot(xc - ax - t * dx, yc - ay - t * dy)
        ev[d < 1.5 * grid.resolution] = rng.uniform(0.3, 3.0)
    return ev


def _random_cones(rng, n: int, z_max: float) -> tuple[list, Cones]:
    cones = []
    for _ in range(n):
        k = int(rng.integers(0, 3))
        zs = sorted(rng.uniform(0.05, 0.7, k).tolist())
        cones.append((rng.uniform(-0.2, 0.7), rng.uniform(-0.2, 0.6), rng.uniform(-4, 4), zs))
    ez = np.full((n, 2), np.inf)
    for i, (_, _, _, zs) in enumerate(cones):
        zz = [z for z in zs if z < z_max]
        ez[i, : len(zz)] = zz
    arr = np.array([c[:3] for c in cones])
    return cones, Cones(arr[:, 0], arr[:, 1], arr[:, 2], ez)


def _band(grid, cone, p, ev, nk) -> np.ndarray:
    """Cells of one cone where the kernel may differ from the reference: within
    SHADOW_BAND cells of the reference's boundary between free and shadowed cells, or
    (dilated by one cell) where the reference's shadow test changes when the cell's
    direction turns by half a ray bin (``beta / nk``) either way: the kernel tests the
    bin's centre ray, up to half a bin off the cell's own direction."""
    _, state, r = cone_model(grid, cone, **_model(p))
    free = state == FREE
    h = 0.5 * p.alpha
    sh = free & shadowed(grid, cone, r, ev, p.shadow_evidence, h)
    half = p.beta / nk
    turned = np.zeros_like(sh)
    for t in (-half, half):
        turned |= free & (shadowed(grid, cone, r, ev, p.shadow_evidence, h, t) != sh)
    return (_dilate(sh, SHADOW_BAND) & _dilate(free & ~sh, SHADOW_BAND)) | _dilate(turned, 1)


@pytest.mark.parametrize(("seed", "beta_deg"), [(0, 6.0), (1, 12.0), (2, 25.0), (3, 40.0)])
def test_kernel_matches_reference_with_shadowing(seed, beta_deg):
    """Random cones over a random evidence grid: each cone's updated cells agree with the
    reference except in the band of its shadow boundary (and there only a few), and the
    map agrees within KERNEL_TOL outside the bands of all cones."""
    rng = np.random.default_rng(100 + seed)
    p = _params(math.radians(beta_deg))
    grid = GridSpec((-0.1, -0.05), 0.004, (150, 190))
    ev = _random_evidence(rng, grid)
    cones_list, cones = _random_cones(rng, 20, p.z_max)
    ref_kw = dict(
        l0=p.l0, lmin=p.clamp_min, lmax=p.clamp_max, shadow_evidence=p.shadow_evidence,
        evidence=ev, **_model(p),
    )  # fmt: skip
    bands = np.zeros(grid.shape, dtype=bool)
    n_shadowed = 0
    for i, cone in enumerate(cones_list):
        one = Cones(cones.x[i : i + 1], cones.y[i : i + 1], cones.theta[i : i + 1],
                    cones.ranges[i : i + 1])  # fmt: skip
        lo = grid.zeros(p.l0)
        apply_cones_to_grid(lo, grid, one, p, evidence=ev)
        ref, _ = reference_map(grid, [cone], **ref_kw)
        band = _band(grid, cone, p, ev, int(shadow_limits(ev, grid, one, p)[1][0]))
        bands |= band
        differ = (lo != 0) != (ref != 0)
        assert not (differ & ~band).any(), i
        assert differ.sum() <= 0.5 * band.sum() + 2, i
        same = ~differ
        assert np.abs(lo - ref)[same].max() <= KERNEL_TOL
        _, state, r = cone_model(grid, cone, **_model(p))
        n_shadowed += int(
            ((state == FREE) & shadowed(grid, cone, r, ev, p.shadow_evidence, 0.01)).sum()
        )
    assert n_shadowed > 1000  # the evidence does shadow a good part of the cones
    lo = grid.zeros(p.l0)
    apply_cones_to_grid(lo, grid, cones, p, evidence=ev)
    ref, _ = reference_map(grid, cones_list, **ref_kw)
    assert np.abs(lo - ref)[~bands].max() <= KERNEL_TOL


def test_evidence_matches_reference():
    rng = np.random.default_rng(7)
    p = _params(math.radians(12.0))
    grid = GridSpec((-0.1, -0.05), 0.004, (150, 190))
    cones_list, cones = _random_cones(rng, 80, p.z_max)
    ev = occupied_evidence(grid, cones, p)
    ref = reference_evidence(grid, cones_list, **_model(p))
    assert np.abs(ev - ref).max() <= 1e-6
    assert np.array_equal(ev != 0, ref != 0)
    assert ev.max() > 2 * p.l_occ  # some cells hit by several cones


def _edge_setup():
    """A straight edge y = 0.5 m seen by perpendicular cones (90 deg, echo at 0.4 m) from
    y = 0.1 m, x = 0.2 .. 0.8 m every 1 cm, then an oblique no-echo cone (45 deg) from (0.2, 0.1)
    whose free sweep crosses the edge near x = 0.6."""
    xs = np.arange(0.2, 0.801, 0.01)
    n = xs.size
    cx = np.concatenate([xs, [0.2]])
    cy = np.full(n + 1, 0.1)
    th = np.concatenate([np.full(n, math.pi / 2), [math.pi / 4]])
    ez = np.full((n + 1, 1), np.inf)
    ez[:n, 0] = 0.4
    grid = GridSpec((0.0, 0.0), 0.002, (400, 500))  # 1.0 x 0.8 m
    return grid, Cones(cx, cy, th, ez)


def _p_at(lo, grid, x, y):
    r, c = grid.world_to_index(x, y)
    return float(1.0 / (1.0 + math.exp(-lo[r, c])))


@pytest.mark.parametrize("shadowing", [True, False])
def test_oblique_no_echo_cone_does_not_erase_a_mapped_edge(shadowing):
    grid, cones = _edge_setup()
    p = MappingParams(
        beta=math.radians(12.0), sigma=math.radians(6.0), z_max=3.0, shadowing=shadowing
    )
    n = len(cones)
    # the oblique cone 15 times (fifteen poses' worth of no-echo sweeps)
    idx = np.concatenate([np.arange(n - 1), np.full(15, n - 1)])
    many = Cones(cones.x[idx], cones.y[idx], cones.theta[idx], cones.ranges[idx])
    lo = grid.zeros(p.l0)
    apply_cones_to_grid(lo, grid, many, p)
    # the oblique axis crosses y = 0.5 at x = 0.6; the edge there
    edge = max(_p_at(lo, grid, 0.6 + d, 0.5) for d in (-0.002, 0.0, 0.002))
    beyond = [_p_at(lo, grid, 0.6 + d, 0.5 + d) for d in (0.03, 0.1, 0.2)]
    if shadowing:
        assert edge >= 0.65
        assert all(b == 0.5 for b in beyond)  # behind the edge: unknown
    else:
        # without shadowing (docs/mapping.md, section 2) the no-echo sweep clears the edge
        assert edge < 0.65
        assert all(b < 0.4 for b in beyond)  # and frees the far side


def test_cells_beyond_a_mapped_edge_stay_unknown():
    """No-echo cones looking straight through a mapped edge (e.g. echoes lost to
    thresholding) leave the far side unknown and the near side free."""
    grid, cones = _edge_setup()
    n = len(cones) - 1
    th = cones.theta.copy()
    ez = cones.ranges.copy()
    ez[::2] = np.inf  # every other perpendicular cone without echo
    p = MappingParams(beta=math.radians(12.0), sigma=math.radians(6.0), z_max=3.0)
    lo = grid.zeros(p.l0)
    apply_cones_to_grid(lo, grid, Cones(cones.x[:n], cones.y[:n], th[:n], ez[:n]), p)
    for x in np.arange(0.3, 0.71, 0.05):
        assert _p_at(lo, grid, x, 0.5) >= 0.65
        assert _p_at(lo, grid, x, 0.3) <= 0.25
        for y in (0.52, 0.6, 0.75):
            assert _p_at(lo, grid, x, y) == 0.5, (x, y)


def test_shadowing_is_bit_identical_for_any_thread_count():
    rng = np.random.default_rng(11)
    p = _params(0.25, z_max=0.6, alpha=0.01, shadow_evidence=0.85)
    grid = GridSpec((-0.1, -0.05), 0.002, (300, 380))
    _, cones = _random_cones(rng, 200, p.z_max)
    before = numba.get_num_threads()
    out = []
    try:
        for t in (1, 2):
            numba.set_num_threads(min(t, numba.config.NUMBA_NUM_THREADS))
            lo = grid.zeros(p.l0)
            n = apply_cones_to_grid(lo, grid, cones, p)
            out.append((lo, n))
    finally:
        numba.set_num_threads(before)
    assert out[0][1] == out[1][1]
    assert np.array_equal(out[0][0].view(np.uint32), out[1][0].view(np.uint32))


def test_shadowing_false_is_design_7():
    """shadowing=False reproduces the original rule (the reference without shadowing)."""
    rng = np.random.default_rng(5)
    p = _params(math.radians(12.0), shadowing=False)
    grid = GridSpec((-0.1, -0.05), 0.004, (150, 190))
    cones_list, cones = _random_cones(rng, 60, p.z_max)
    lo = grid.zeros(p.l0)
    n = apply_cones_to_grid(lo, grid, cones, p)
    ref, n_ref = reference_map(
        grid, cones_list, l0=p.l0, lmin=p.clamp_min, lmax=p.clamp_max, **_model(p)
    )
    assert n == n_ref and np.abs(lo - ref).max() <= KERNEL_TOL


def test_unsorted_echo_ranges_are_refused():
    """The bands assume each cone's ranges ascending (a cell in an earlier band lies in
    the previous one): a hand-made Cones with ranges out of order is an input error."""
    from ogm.errors import MappingInputError

    grid = GridSpec((0.0, 0.0), 0.004, (50, 50))
    p = _params(math.radians(12.0))
    bad = Cones(np.array([0.1]), np.array([0.1]), np.array([0.3]), np.array([[0.15, 0.08]]))
    with pytest.raises(MappingInputError, match="ascending"):
        apply_cones_to_grid(grid.zeros(p.l0), grid, bad, p)
    ok = Cones(bad.x, bad.y, bad.theta, np.array([[0.08, np.inf]]))
    assert apply_cones_to_grid(grid.zeros(p.l0), grid, ok, p) > 0
