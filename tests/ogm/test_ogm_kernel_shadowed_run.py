"""The free loop of the cone kernel (ogm._kernel._free_loop) on single rows: its shadowed
variants against NumPy (which cells they update, ``r <= limit[bin(phi)]``, and their
log-odds, for run lengths around the vector width: vector body, remainder, short runs;
random limits that shadow part of each run), the float32 one (16 cells a 512-bit vector)
and both float64 ones; each shadowed variant against its plain twin; and the kernel's
compiled angle wrap against :func:`gwcore.frames.wrap_angle`."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from gwcore.frames import wrap_angle
from ogm import _kernel

Z_MAX, L_FREE, L0, LMIN, LMAX = 3.0, 0.4, 0.0, -2.0, 3.5
#: one beta per arithmetic of the free loop: float32, float64, float64 range-reduced atan
BETAS = [math.radians(12.0), math.radians(25.0), math.radians(40.0)]


def _model(beta):
    return _kernel._Model(beta, math.tan(beta), Z_MAX, 0.005, np.float32(1.0), 0.85, L_FREE,
                          L0, LMIN, LMAX)  # fmt: skip


def _numpy_row(row, c0, c1, x0, res, ax, dy, theta, lims, beta):
    """The same cells in float64: (updated mask over row, new row)."""
    ix = np.arange(c0, c1 + 1)
    dx = x0 + (ix + 0.5) * res - ax
    r = np.hypot(dx, dy)
    phi = np.arctan2(dy * math.cos(theta) - dx * math.sin(theta),
                     dx * math.cos(theta) + dy * math.sin(theta))  # fmt: skip
    nb = lims.size
    bi = np.clip(((phi + beta) * nb / (2 * beta)).astype(int), 0, nb - 1)
    free = r <= lims[bi]
    a = -0.5 * L_FREE
    inc = a * ((Z_MAX - r) / Z_MAX + (beta - np.abs(phi)) / beta)
    new = row.astype(np.float64).copy()
    seg = np.clip(new[ix] + inc - L0, LMIN, LMAX)
    new[ix] = np.where(free, seg, new[ix])
    mask = np.zeros(row.size, dtype=bool)
    mask[ix] = free
    return mask, new, r, lims[bi]


def _runs(rng, n_cells, beta, trials=40):
    """Rows through random cones whose cells c0..c1 all lie in the wedge: (theta, ax, dy,
    c0, c1, dx, u, w)."""
    res, x0, nx = 0.001, 0.0, 2000
    for _ in range(trials):
        theta = rng.uniform(-math.pi, math.pi)
        # distance of the row's middle along the axis: far enough that the row's cut
        # through the wedge (>= 2 r tan(beta)) can hold the run
        r_lo = max(0.05, 0.7 * n_cells * res / math.tan(beta))
        rng_r = rng.uniform(r_lo, r_lo + 0.5)
        ax = 1.0 - rng_r * math.cos(theta)
        dy = rng_r * math.sin(theta)
        # columns around the axis point, inside the wedge
        mid = int((ax + rng_r * math.cos(theta) - x0) / res)
        c0 = max(0, mid - n_cells // 2)
        c1 = min(nx - 1, c0 + n_cells - 1)
        ix = np.arange(c0, c1 + 1)
        dx = x0 + (ix + 0.5) * res - ax
        u = dx * math.cos(theta) + dy * math.sin(theta)
        w = dy * math.cos(theta) - dx * math.sin(theta)
        if not (u > 0).all() or (np.abs(w) > u * math.tan(beta)).any():
            continue  # the row leaves the wedge: not a free run
        yield theta, ax, dy, c0, c1, dx, u, w


def _frame(ax, dy, theta):
    return _kernel._RowFrame(0.0, 0.001, ax, dy, math.cos(theta), math.sin(theta))


@pytest.mark.parametrize("beta", BETAS)
@pytest.mark.parametrize("n_cells", [1, 7, 15, 16, 17, 31, 32, 33, 63, 100, 257])
def test_shadowed_run_matches_numpy(n_cells, beta):
    rng = np.random.default_rng(n_cells)
    nx = 2000
    tested = shadowed = 0
    for theta, ax, dy, c0, c1, dx, u, w in _runs(rng, n_cells, beta):
        ix = np.arange(c0, c1 + 1)
        nb = int(rng.integers(8, 513))
        r_mid = float(np.hypot(dx, dy).mean())
        lims = rng.uniform(0.9 * r_mid, 1.1 * r_mid, nb).astype(np.float32)
        row = rng.uniform(-1, 1, nx).astype(np.float32)
        mask, ref, r, lim_c = _numpy_row(row, c0, c1, 0.0, 0.001, ax, dy, theta, lims, beta)
        out = row.copy()
        n = _kernel._free_cells(out, c0, c1, _frame(ax, dy, theta), _model(beta), lims, True)
        changed = out != row
        # float32 r and phi: a cell may differ only within 1e-5 of its limit (r) or
        # of a bin boundary (its bin's neighbour then decides)
        edge = np.zeros(nx, dtype=bool)
        edge[ix] = np.abs(r - lim_c) <= 1e-5 * r
        tb = (np.arctan2(w, u) + beta) * nb / (2 * beta)
        edge[ix] |= np.abs(tb - np.round(tb)) < 1e-3
        assert not ((changed != mask) & ~edge).any()
        assert n == int(changed.sum()) or edge.any()
        both = changed & mask
        assert np.abs(out[both] - ref[both]).max(initial=0.0) <= 1e-5
        tested += 1
        shadowed += int(n < c1 - c0 + 1)
    assert tested >= 10 and shadowed >= 3  # runs were tested, partly shadowed


@pytest.mark.parametrize("beta", BETAS)
@pytest.mark.parametrize("n_cells", [5, 16, 33, 257])
def test_shadowed_variant_computes_cells_like_the_plain_one(n_cells, beta):
    """With limits beyond every cell the shadowed variant updates every cell of the run
    to the same float32 bits as the plain one (the one loop, one arithmetic)."""
    rng = np.random.default_rng(100 + n_cells)
    tested = 0
    for theta, ax, dy, c0, c1, _, _, _ in _runs(rng, n_cells, beta, trials=20):
        row = rng.uniform(-1, 1, 2000).astype(np.float32)
        lims = np.full(int(rng.integers(8, 513)), _kernel._F32_MAX, dtype=np.float32)
        plain, shadow = row.copy(), row.copy()
        f, m = _frame(ax, dy, theta), _model(beta)
        assert _kernel._free_cells(plain, c0, c1, f, m, lims, False) == c1 - c0 + 1
        assert _kernel._free_cells(shadow, c0, c1, f, m, lims, True) == c1 - c0 + 1
        assert not np.array_equal(plain, row)
        assert np.array_equal(plain.view(np.uint32), shadow.view(np.uint32))
        tested += 1
    assert tested >= 5


@njit
def _compiled_wrap(a):
    out = np.empty_like(a)
    for i in range(a.size):
        out[i] = _kernel._wrap_angle(a[i])
    return out


def test_compiled_wrap_is_wrap_angle():
    """The kernel's compiled twin of wrap_angle gives the same float64 for every angle:
    the edges +-pi, multiples of pi, neighbours of both, and random angles up to 1e6."""
    rng = np.random.default_rng(5)
    k = np.arange(-8, 9, dtype=np.float64)
    edges = np.concatenate([k * np.pi, (k + 0.5) * np.pi])
    near = np.concatenate([np.nextafter(edges, np.inf), np.nextafter(edges, -np.inf)])
    a = np.concatenate([edges, near, rng.uniform(-10, 10, 20000), rng.uniform(-1e6, 1e6, 2000),
                        [0.0, -0.0, 1e-300]])  # fmt: skip
    got = _compiled_wrap(a)
    want = wrap_angle(a)
    assert np.array_equal(got.view(np.uint64), want.view(np.uint64))
    assert got.max() == np.pi and got.min() > -np.pi


def test_sector_row_test_is_that_of_the_former_wrap():
    """The rows of a cone's sector test ``|wrap(+-pi/2 - theta)| <= beta``. The kernel
    wrapped with ``a - 2 pi floor((a + pi) / (2 pi))`` to [-pi, pi) before it took
    wrap_angle's twin; for the angles of cones (|theta| < 2 pi) the two tests agree for
    every beta < pi/2, so no row span, and no map, changed."""
    rng = np.random.default_rng(6)
    th = np.concatenate([rng.uniform(-2 * np.pi, 2 * np.pi, 20000),
                         np.arange(-8, 9) * np.pi / 4])  # fmt: skip
    for a in (0.5 * np.pi - th, -0.5 * np.pi - th):
        old = np.abs(a - 2.0 * np.pi * np.floor((a + np.pi) / (2.0 * np.pi)))
        new = np.abs(_compiled_wrap(a))
        for beta in np.concatenate([rng.uniform(0, np.pi / 2, 50), [np.pi / 4]]):
            assert np.array_equal(old <= beta, new <= beta)
        # where the two differ at all it is by rounding near pi, far from any beta
        assert np.all((old == new) | (np.minimum(old, new) > 3.0))
