"""Compiled loops of the planner (numba): shortest paths on the planning grid and the
unknown cells a pose's beams would see.

Cells are indexed ``(row, col) = (iy, ix)`` as in the maps (docs/design.md, Frames and
the grid); lengths are in cells here, the callers convert to metres.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["path_costs", "beam_gain"]

_SQRT2 = math.sqrt(2.0)


@njit(cache=True)
def _sift_down(hk: np.ndarray, hv: np.ndarray, n: int) -> None:
    i = 0
    while True:
        c = 2 * i + 1
        if c >= n:
            return
        if c + 1 < n and hk[c + 1] < hk[c]:
            c += 1
        if hk[c] < hk[i]:
            hk[i], hk[c] = hk[c], hk[i]
            hv[i], hv[c] = hv[c], hv[i]
            i = c
        else:
            return


@njit(cache=True)
def _sift_up(hk: np.ndarray, hv: np.ndarray, i: int) -> None:
    while i > 0:
        parent = (i - 1) // 2
        if hk[i] < hk[parent]:
            hk[i], hk[parent] = hk[parent], hk[i]
            hv[i], hv[parent] = hv[parent], hv[i]
            i = parent
        else:
            return


@njit(cache=True)
def path_costs(free: np.ndarray, start_row: int, start_col: int) -> tuple[np.ndarray, np.ndarray]:
    """Dijkstra over the 8-connected cells where ``free`` (bool (ny, nx)) is True, from
    ``(start_row, start_col)``: the path length of every cell (cells; ``inf`` where not
    reachable) and the flat index of its predecessor (-1 at the start and where not
    reached). Diagonal steps cost sqrt(2) and may not cut a corner (both side cells
    must be free). Ties are broken by the heap's order, which depends only on the
    input."""
    ny, nx = free.shape
    dist = np.full(ny * nx, np.inf)
    prev = np.full(ny * nx, -1, dtype=np.int64)
    if not (0 <= start_row < ny and 0 <= start_col < nx) or not free[start_row, start_col]:
        return dist.reshape(ny, nx), prev.reshape(ny, nx)
    cap = 8 * ny * nx + 1
    hk = np.empty(cap)
    hv = np.empty(cap, dtype=np.int64)
    s = start_row * nx + start_col
    dist[s] = 0.0
    hk[0], hv[0] = 0.0, s
    n = 1
    drs = np.array([-1, 1, 0, 0, -1, -1, 1, 1])
    dcs = np.array([0, 0, -1, 1, -1, 1, -1, 1])
    while n > 0:
        d, v = hk[0], hv[0]
        n -= 1
        hk[0], hv[0] = hk[n], hv[n]
        _sift_down(hk, hv, n)
        if d > dist[v]:
            continue
        r, c = v // nx, v % nx
        for k in range(8):
            rr, cc = r + drs[k], c + dcs[k]
            if rr < 0 or rr >= ny or cc < 0 or cc >= nx or not free[rr, cc]:
                continue
            step = 1.0
            if k >= 4:
                if not (free[r, cc] and free[rr, c]):
                    continue
                step = _SQRT2
            w = rr * nx + cc
            nd = d + step
            if nd < dist[w]:
                dist[w] = nd
                prev[w] = v
                hk[n], hv[n] = nd, w
                _sift_up(hk, hv, n)
                n += 1
    return dist.reshape(ny, nx), prev.reshape(ny, nx)


@njit(cache=True)
def beam_gain(
    unknown: np.ndarray,
    blocked: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    angles: np.ndarray,
    beta: float,
    reach: float,
    n_rays: int,
) -> np.ndarray:
    """Unknown cells each candidate cell would see: for candidate i at the centre of
    cell ``(rows[i], cols[i])`` and every beam direction of ``angles`` (rad), ``n_rays``
    rays spread evenly over ``[-beta, beta]`` (rad) are marched cell by cell (half-cell
    steps) up to ``reach`` cells or the first ``blocked`` cell; the distinct unknown
    cells they cross are counted (bool grids (ny, nx)). Returns (n,) int64."""
    ny, nx = unknown.shape
    out = np.zeros(rows.size, dtype=np.int64)
    seen = np.zeros((ny, nx), dtype=np.int64)
    for i in range(rows.size):
        y0, x0 = rows[i] + 0.5, cols[i] + 0.5
        count = 0
        for a in angles:
            for j in range(n_rays):
                phi = a + (-beta + 2.0 * beta * j / (n_rays - 1) if n_rays > 1 else 0.0)
                dx, dy = math.cos(phi), math.sin(phi)
                t = 0.5
                while t < reach:
                    c = int(math.floor(x0 + t * dx))
                    r = int(math.floor(y0 + t * dy))
                    if r < 0 or r >= ny or c < 0 or c >= nx or blocked[r, c]:
                        break
                    if unknown[r, c] and seen[r, c] != i + 1:
                        seen[r, c] = i + 1
                        count += 1
                    t += 0.5
        out[i] = count
    return out
