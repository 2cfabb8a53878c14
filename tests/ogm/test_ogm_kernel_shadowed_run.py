"""The shadowed float32 free loop (ogm._kernel._free_run_f32_sh, 16 cells a 512-bit
vector) against NumPy on single rows: which cells it updates (``r <= limit[bin(phi)]``)
and their log-odds, for run lengths around the vector width (vector body, remainder,
short runs) and random limits that shadow part of each run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ogm import _kernel

BETA = math.radians(12.0)
Z_MAX, L_FREE, L0, LMIN, LMAX = 3.0, 0.4, 0.0, -2.0, 3.5


def _numpy_row(row, c0, c1, x0, res, ax, dy, theta, lims):
    """The same cells in float64: (updated mask over row, new row)."""
    ix = np.arange(c0, c1 + 1)
    dx = x0 + (ix + 0.5) * res - ax
    r = np.hypot(dx, dy)
    phi = np.arctan2(dy * math.cos(theta) - dx * math.sin(theta),
                     dx * math.cos(theta) + dy * math.sin(theta))  # fmt: skip
    nb = lims.size
    bi = np.clip(((phi + BETA) * nb / (2 * BETA)).astype(int), 0, nb - 1)
    free = r <= lims[bi]
    a = -0.5 * L_FREE
    inc = a * ((Z_MAX - r) / Z_MAX + (BETA - np.abs(phi)) / BETA)
    new = row.astype(np.float64).copy()
    seg = np.clip(new[ix] + inc - L0, LMIN, LMAX)
    new[ix] = np.where(free, seg, new[ix])
    mask = np.zeros(row.size, dtype=bool)
    mask[ix] = free
    return mask, new, r, lims[bi]


@pytest.mark.parametrize("n_cells", [1, 7, 15, 16, 17, 31, 32, 33, 63, 100, 257])
def test_shadowed_run_matches_numpy(n_cells):
    rng = np.random.default_rng(n_cells)
    res, x0 = 0.001, 0.0
    nx = 2000
    tested = shadowed = 0
    for trial in range(40):
        theta = rng.uniform(-math.pi, math.pi)
        # distance of the row's middle along the axis: far enough that the row's cut
        # through the wedge (>= 2 r tan(beta)) can hold the run
        r_lo = max(0.05, 0.7 * n_cells * res / math.tan(BETA))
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
        if not (u > 0).all() or (np.abs(w) > u * math.tan(BETA)).any():
            continue  # the row leaves the wedge: not a free run
        nb = int(rng.integers(8, 513))
        r_mid = float(np.hypot(dx, dy).mean())
        lims = rng.uniform(0.9 * r_mid, 1.1 * r_mid, nb).astype(np.float32)
        row = rng.uniform(-1, 1, nx).astype(np.float32)
        mask, ref, r, lim_c = _numpy_row(row, c0, c1, x0, res, ax, dy, theta, lims)
        out = row.copy()
        a = -0.5 * L_FREE
        n = _kernel._free_run_f32_sh(
            out, c0, c1, np.float32(_kernel._dx(c0, x0, res, ax)), np.float32(res),
            np.float32(dy), np.float32(math.cos(theta)), np.float32(math.sin(theta)),
            np.float32(2 * a - L0), np.float32(-a / Z_MAX), np.float32(-a / BETA),
            np.float32(LMIN), np.float32(LMAX), np.float32(BETA),
            np.float32(nb / (2 * BETA)), lims,
        )  # fmt: skip
        changed = out != row
        # float32 r and phi: a cell may differ only within 1e-5 of its limit (r) or
        # of a bin boundary (its bin's neighbour then decides)
        edge = np.zeros(nx, dtype=bool)
        edge[ix] = np.abs(r - lim_c) <= 1e-5 * r
        tb = (np.arctan2(w, u) + BETA) * nb / (2 * BETA)
        edge[ix] |= np.abs(tb - np.round(tb)) < 1e-3
        assert not ((changed != mask) & ~edge).any(), trial
        assert n == int(changed.sum()) or edge.any(), trial
        both = changed & mask
        assert np.abs(out[both] - ref[both]).max(initial=0.0) <= 1e-5, trial
        tested += 1
        shadowed += int(n < c1 - c0 + 1)
    assert tested >= 10 and shadowed >= 3  # runs were tested, partly shadowed
