"""The shadow limits (ogm._shadow_kernel) against a brute-force ray march in NumPy.

The truth is the rule of docs/mapping.md and tests/ogm/reference_model.py, marched sample
by sample: ray k of a cone leaves the apex at the centre of angular bin k and is sampled
every half cell from one cell out, ``s = j res / 2`` for ``j = 2 .. floor(R / step)``
(``R = min(r_free + h, farthest grid corner)``); the cell of a sample is
``floor((apex + s u - origin) / res)``; the first sample in a cell with ``ev >= thr``
gives the limit ``s - h`` (if ``s - h < r_free``). The kernel projects the reflector
cells onto the rays instead; the two may differ only where a sample lies on a cell
boundary to rounding (the march's ``floor`` and the kernel's slab test then round the
other way), which the test checks for every bin that differs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ogm._kernel import ConeArrays, GridFrame
from ogm._shadow_kernel import TILE, reflector_cells, shadow_limits
from ogm.grid import GridSpec

K_CAP = 512


def _kernel_cones(x, y, th, r_free):
    """The cones as the kernel takes them (the echo ranges are not read)."""
    return ConeArrays(x, y, th, np.full((x.size, 1), np.inf), r_free)


def _march(ev, grid, ax, ay, th, rf, beta, h, thr):
    """Brute force: (limits (nk,), nk, ray directions (nk, 2))."""
    ny, nx = ev.shape
    res = grid.resolution
    x0, y0 = grid.origin
    corners = [(x0, y0), (x0 + nx * res, y0), (x0, y0 + ny * res), (x0 + nx * res, y0 + ny * res)]
    far = max(math.hypot(qx - ax, qy - ay) for qx, qy in corners)
    reach = min(rf + h, far)
    nk = min(K_CAP, max(8, math.ceil(2 * beta * reach / res)))
    ang = th - beta + (np.arange(nk) + 0.5) * 2 * beta / nk
    u = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    step = 0.5 * res
    j = np.arange(2, math.floor(reach / step) + 1)
    s = j * step
    px = ax + s[None, :] * u[:, 0:1]
    py = ay + s[None, :] * u[:, 1:2]
    ix = np.floor((px - x0) / res).astype(np.int64)
    iy = np.floor((py - y0) / res).astype(np.int64)
    inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    hit = np.zeros(ix.shape, dtype=bool)
    hit[inside] = ev[iy[inside], ix[inside]] >= thr
    lim = np.full(nk, np.inf)
    first = np.argmax(hit, axis=1)
    has = hit.any(axis=1)
    sh = s[first]
    ok = has & (sh - h < rf)
    lim[ok] = sh[ok] - h
    return lim, nk, u


def _evidence(rng, grid):
    """Thick random segments of reflector cells (values around the threshold 1.0) and a
    blob, over a weak background."""
    xc, yc = grid.cell_centres()
    ev = rng.uniform(0.0, 0.5, grid.shape).astype(np.float32)
    x0, y0, x1, y1 = grid.extent
    for _ in range(7):
        ax, bx = rng.uniform(x0, x1, 2)
        ay, by = rng.uniform(y0, y1, 2)
        dx, dy = bx - ax, by - ay
        t = np.clip(((xc - ax) * dx + (yc - ay) * dy) / (dx * dx + dy * dy), 0, 1)
        d = np.hypot(xc - ax - t * dx, yc - ay - t * dy)
        ev[d < rng.uniform(0.6, 3.0) * grid.resolution] = rng.uniform(0.5, 3.0)
    cx, cy = rng.uniform(x0, x1), rng.uniform(y0, y1)
    ev[np.hypot(xc - cx, yc - cy) < 0.03] = 2.0
    return ev


def _cones(rng, grid, n):
    """Apexes on cell corners and edges (as poses on a round-number path are), and
    anywhere; directions along the axes, and anywhere."""
    x0, y0, x1, y1 = grid.extent
    res = grid.resolution
    out = []
    for i in range(n):
        ax, ay = rng.uniform(x0 - 0.05, x1 + 0.05), rng.uniform(y0 - 0.05, y1 + 0.05)
        if i % 3 == 0:  # on a cell corner
            ax = x0 + round((ax - x0) / res) * res
            ay = y0 + round((ay - y0) / res) * res
        elif i % 3 == 1:  # on a horizontal cell edge
            ay = y0 + round((ay - y0) / res) * res
        th = rng.uniform(-math.pi, math.pi) if i % 2 else rng.integers(-2, 3) * math.pi / 2
        rf = rng.uniform(0.02, 0.8) if i % 5 else 3.0
        out.append((ax, ay, th, rf))
    return out


def _near_boundary(p, origin, res, tol=1e-9):
    """Is the point within ``tol`` of a cell boundary line (in x or in y)?"""
    fx = (p[0] - origin[0]) / res
    fy = (p[1] - origin[1]) / res
    return min(abs(fx - round(fx)), abs(fy - round(fy))) * res < tol


@pytest.mark.parametrize(
    ("seed", "beta_deg"), [(0, 12.48), (1, 6.0), (2, 30.0), (3, 60.0), (5, 85.0)]
)
def test_limits_match_a_brute_force_march(seed, beta_deg):
    rng = np.random.default_rng(seed)
    grid = GridSpec((-0.1, -0.05), 0.004, (140, 170))
    ev = _evidence(rng, grid)
    thr, h, beta = 1.0, 0.005, math.radians(beta_deg)
    cones = _cones(rng, grid, 60)
    cx, cy, th, rf = (np.array(v, dtype=np.float64) for v in zip(*cones, strict=True))
    tiles, ends, cells = reflector_cells(ev, thr)
    tab, nk = shadow_limits(ev, (tiles, ends, cells), GridFrame(*grid.origin, grid.resolution),
                            _kernel_cones(cx, cy, th, rf), beta, h, thr, K_CAP)  # fmt: skip
    n_bins = n_limited = n_differ = 0
    for c, (ax, ay, t, r) in enumerate(cones):
        lim, k, u = _march(ev, grid, ax, ay, t, r, beta, h, thr)
        assert nk[c] == k
        got = tab[c, :k].astype(np.float64)
        assert np.all(np.isinf(tab[c, k:]))
        n_bins += k
        n_limited += int(np.isfinite(lim).sum())
        same = (got == np.float32(lim)) | (np.isinf(got) & np.isinf(lim))
        step = 0.5 * grid.resolution
        for b in np.flatnonzero(~same):
            n_differ += 1
            # the earlier of the two hits, as the exact sample j * step (the kernel's
            # limit is float32)
            s = min(round((v + h) / step) for v in (got[b], lim[b]) if v < np.inf) * step
            assert _near_boundary((ax + s * u[b, 0], ay + s * u[b, 1]), grid.origin,
                                  grid.resolution), (c, b, got[b], lim[b])  # fmt: skip
    assert n_limited > 0.2 * n_bins  # the evidence does limit a good part of the rays
    assert n_differ <= 0.01 * n_bins


@pytest.mark.parametrize("k2", [0.5, 12.5, 200.0, 5e4])
def test_gauss_f32_against_numpy(k2):
    """The float32 occupied increment factor ``exp(-k2 atan(q)^2)`` (Cephes ``atanf`` with
    its range reduction, ``expf`` clamped at -87) against NumPy in float64, over the three
    ranges of the reduction and up to the clamp."""
    from numba import njit

    from ogm._kernel import _gauss_f32

    @njit
    def many(q, k):
        out = np.empty(q.size, dtype=np.float32)
        for i in range(q.size):
            out[i] = _gauss_f32(q[i], k)
        return out

    q = np.concatenate([[0.0], np.geomspace(1e-6, 1e3, 4000)]).astype(np.float32)
    got = many(q, np.float32(k2)).astype(np.float64)
    want = np.exp(-k2 * np.arctan(q.astype(np.float64)) ** 2)
    x = k2 * np.arctan(q.astype(np.float64)) ** 2
    normal = x < 87.0
    # float32: ~2e-7 from atanf and expf, and the rounding of the argument x (~6e-8 x)
    tol = (2e-6 + 3e-7 * x) * want
    assert np.all(np.abs(got - want)[normal] <= tol[normal])
    assert np.all(got[~normal] <= 2e-38)  # clamped: ~exp(-87), nothing added can tell
    assert got[0] == 1.0


def test_reflector_cells_are_the_boundary_cells_by_tile():
    rng = np.random.default_rng(4)
    grid = GridSpec((0.0, 0.0), 0.004, (75, 90))  # partial tiles on both borders
    ev = _evidence(rng, grid)
    thr = 1.0
    tiles, ends, cells = reflector_cells(ev, thr)
    s = ev >= thr
    pad = np.pad(s, 1, constant_values=False)
    all8 = np.ones_like(s)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            all8 &= pad[1 + di : 1 + di + s.shape[0], 1 + dj : 1 + dj + s.shape[1]]
    expect = s & ~all8  # a neighbour that is not a reflector cell, or off the grid
    got = np.zeros_like(s)
    got[cells[:, 0], cells[:, 1]] = True
    assert np.array_equal(got, expect)
    assert cells.shape[0] == expect.sum()  # each once
    for t in range(tiles.shape[0]):
        q = cells[tiles[t, 2] : ends[t]]
        assert q.shape[0] > 0
        assert np.all(q[:, 0] // TILE == tiles[t, 0]) and np.all(q[:, 1] // TILE == tiles[t, 1])
    assert ends[-1] == cells.shape[0]


def test_apex_inside_a_reflector_stops_every_ray_at_the_first_sample():
    """A sensor sitting in a reflector region: every ray ends at its first sample, one
    cell out (interior reflector cells around the apex count; they are not boundary
    cells)."""
    grid = GridSpec((0.0, 0.0), 0.002, (100, 100))
    ev = np.zeros(grid.shape, dtype=np.float32)
    ev[30:70, 30:70] = 5.0
    tiles, ends, cells = reflector_cells(ev, 1.0)
    h = 0.0005
    one = np.array([0.1])
    for th in (0.0, 0.7, -2.0):
        tab, nk = shadow_limits(ev, (tiles, ends, cells), GridFrame(0.0, 0.0, grid.resolution),
                                _kernel_cones(one, one.copy(), np.array([th]), np.array([0.5])),
                                math.radians(12.0), h, 1.0, K_CAP)  # fmt: skip
        assert np.allclose(tab[0, : nk[0]], grid.resolution - h)
