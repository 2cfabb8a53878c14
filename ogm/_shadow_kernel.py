"""Compiled shadow limits (numba): where each ray of a cone first meets a reflector.

Reflector shadowing (docs/mapping.md, section 2) stops the free region of a cone, ray by
ray, at the first cell of the occupied evidence ``E`` with ``E >= thr`` (a *reflector
cell*). The rule is the one of the reference (tests/ogm/reference_model.py): ray k of cone
c leaves the apex at the centre of angular bin k and is sampled every half cell from one
cell out, ``s = j res / 2`` for ``j = 2, 3, ...``, up to the cone's reach; the first
sample that falls in a reflector cell ends the ray.

Instead of marching every ray through the grid, the kernel projects the reflector cells
onto the rays: for each cell it finds the bins whose centre ray crosses the cell's square
and, on each, the first sample inside the square (a slab test); a ray's first hit is the
nearest of these. Only the *boundary* reflector cells are projected (those with a
neighbour, of the 8, that is not one, or on the grid's border), because the sample before
a ray's first hit lies in a neighbouring cell that is not a reflector (samples half a cell
apart are in the same or neighbouring cells; outside the grid nothing blocks), except for
the first sample of each ray, which is within a cell of the apex: the reflector cells
around the apex are projected too. The cells are bucketed in square tiles, and a cone
visits only the tiles whose circumscribed disc meets its wedge and reach.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ._kernel import ConeArrays, GridFrame, _atan_pos, _row_stride, _simd_hints

__all__ = ["reflector_cells", "shadow_limits", "TILE"]

#: Side (cells) of the tiles that bucket the boundary reflector cells.
TILE = 16
#: Half the apex neighbourhood (cells) whose reflector cells, interior ones too, are
#: projected for every cone: a ray's first sample is one cell out (``s = res``), so it lies
#: in the apex's cell or a neighbour; 2 leaves a cell of margin.
_NEAR = 2


@njit(cache=True, parallel=True, error_model="numpy")
def _boundary_mask(ev: np.ndarray, thr: float) -> np.ndarray:
    """uint8 (ny, nx): 1 where ``ev >= thr`` and a neighbour (of the 8) is not, or the
    cell is on the grid's border."""
    ny, nx = ev.shape
    out = np.zeros((ny, nx), dtype=np.uint8)
    for iy in prange(ny):
        for ix in range(nx):
            if not ev[iy, ix] >= thr:
                continue
            edge = iy == 0 or iy == ny - 1 or ix == 0 or ix == nx - 1
            if not edge:
                for jy in range(iy - 1, iy + 2):
                    for jx in range(ix - 1, ix + 2):
                        edge = edge or not ev[jy, jx] >= thr
            out[iy, ix] = 1 if edge else 0
    return out


@njit(cache=True, error_model="numpy")
def reflector_cells(ev: np.ndarray, thr: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The boundary reflector cells of ``ev`` bucketed by ``TILE`` x ``TILE`` tiles.

    Returns ``tiles`` (m, 3) int64, the non-empty tiles ``(tile row, tile column, first
    cell)``, ``ends`` (m,) int64 (one past each tile's last cell) and ``cells`` (n, 2)
    int32, ``(row, column)`` of each cell, tile by tile."""
    ny, nx = ev.shape
    mask = _boundary_mask(ev, thr)
    n = 0
    for iy in range(ny):
        for ix in range(nx):
            n += mask[iy, ix]
    cells = np.empty((n, 2), dtype=np.int32)
    ty_n, tx_n = -(-ny // TILE), -(-nx // TILE)
    tiles = np.empty((ty_n * tx_n, 3), dtype=np.int64)
    ends = np.empty(ty_n * tx_n, dtype=np.int64)
    m = 0
    k = 0
    for ty in range(ty_n):
        for tx in range(tx_n):
            k0 = k
            for iy in range(ty * TILE, min(ny, ty * TILE + TILE)):
                for ix in range(tx * TILE, min(nx, tx * TILE + TILE)):
                    if mask[iy, ix]:
                        cells[k, 0], cells[k, 1] = iy, ix
                        k += 1
            if k > k0:
                tiles[m, 0], tiles[m, 1], tiles[m, 2] = ty, tx, k0
                ends[m] = k
                m += 1
    return tiles[:m].copy(), ends[:m].copy(), cells


@njit(cache=True, inline="always", error_model="numpy")
def _project(
    ex0: float, ex1: float, ey0: float, ey1: float, res: float, b_lo: int, b_hi: int,
    iux: np.ndarray, iuy: np.ndarray, j_max: float, best: np.ndarray,
) -> None:  # fmt: skip
    """Lower ``best[b]`` (bins ``b_lo..b_hi``) to the first sample ``s = j res / 2``
    (``2 <= j <= j_max``) of ray b inside the cell ``[ex0, ex1] x [ey0, ey1]``
    (coordinates relative to the apex, each bound computed as ``x0 + i res - ax`` so that
    neighbouring cells share it to the bit and no ray slips between them), if there is
    one: a slab test with the inverse direction ``(iux[b], iuy[b])`` (finite: a zero
    component is stored as 1e-300, see :func:`shadow_limits`). Branch-free (a cell spans
    a few bins, except near the apex)."""
    step = 0.5 * res
    istep = 2.0 / res
    for b in range(b_lo, b_hi + 1):
        ta, tb = ex0 * iux[b], ex1 * iux[b]
        tc, td = ey0 * iuy[b], ey1 * iuy[b]
        t_in = max(max(0.0, min(ta, tb)), min(tc, td))
        t_out = min(max(ta, tb), max(tc, td))
        j = max(2.0, math.ceil(t_in * istep))
        s = j * step
        ok = (t_in <= t_out) & (j <= j_max) & (s <= t_out)
        cand = s if ok else np.inf
        best[b] = cand if cand < best[b] else best[b]


@njit(cache=True, error_model="numpy")
def _bins_of_cells(
    px: np.ndarray, py: np.ndarray, ax: float, ay: float, res: float, ct: float,
    st: float, b0: float, idphi: float, b_lo: np.ndarray, b_hi: np.ndarray,
    dist: np.ndarray,
) -> None:  # fmt: skip
    """For each cell centre ``(px[q], py[q])``: ``b_lo[q]..b_hi[q]``, the bins (floats,
    not clipped) whose centre direction lies within the cell's angular extent seen from
    the apex ``(ax, ay)``, widened (``asin(x) <= x (1 + x^2 / 5)`` for the half-diagonal
    over the distance ``x <= 0.36``, i.e. distance >= 2 cells; nearer cells are tested
    against every bin), and ``dist[q]``, the centre's distance. ``b0 = beta + dphi / 2``,
    ``idphi = 1 / dphi``. Angles from a branch-free ``atan2`` (Cephes ``atan`` of
    ``|w| / |u|`` in the beam frame, reflected), so that LLVM vectorises the loop."""
    _simd_hints()  # type: ignore[call-arg]
    rho = 0.5 * math.sqrt(2.0) * res
    for q in range(px.shape[0]):
        dx = px[q] - ax
        dy = py[q] - ay
        d = math.sqrt(dx * dx + dy * dy)
        u = dx * ct + dy * st
        w = dy * ct - dx * st
        au = u if u >= 0.0 else -u
        aw = w if w >= 0.0 else -w
        a = _atan_pos(aw / au)
        a = a if u > 0.0 else math.pi - a
        phi = a if w >= 0.0 else -a
        xs = rho / d
        # + 1e-12 rad: rounding, and the drift of the rotated bin directions (~nk 1e-16)
        half = xs * (1.0 + 0.2 * xs * xs) + 1e-12
        b_lo[q] = np.ceil((phi - half + b0) * idphi - 1.0)
        b_hi[q] = np.floor((phi + half + b0) * idphi - 1.0)
        dist[q] = d


@njit(cache=True, parallel=True, error_model="numpy")
def shadow_limits(
    ev: np.ndarray,
    reflectors: tuple[np.ndarray, np.ndarray, np.ndarray],
    frame: GridFrame,
    cones: ConeArrays,
    beta: float,
    h: float,
    thr: float,
    k_cap: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Per cone, the free limit of each of ``nk[c]`` ray bins across the cone.

    Ray k of cone c leaves the apex at ``theta - beta + (k + 1/2) * 2 beta / nk[c]`` (the
    centre of bin k) and is sampled every half cell from one cell out, ``s = res,
    1.5 res, 2 res, ...`` up to the reach ``R = min(r_free[c] + h, farthest grid
    corner)``. At the first sample in a reflector cell (``ev >= thr``) with ``s - h <
    r_free[c]``: limit ``s - h``; else ``inf`` (the cone's own free limit applies).
    ``nk[c] = ceil(2 beta R / res)`` clipped to ``[8, k_cap]``: neighbouring rays are at
    most one cell apart at the reach unless capped.

    ``reflectors``: ``(tiles, ends, cells)``, the :func:`reflector_cells` of ``ev``;
    ``ev`` itself is read only around each apex (see the module's docstring). ``cones``:
    apexes, directions and free radii ``r_free`` (m; ``cones.ranges`` is not read).
    ``beta`` (rad): the cones' half-angle; ``h`` (m): half the band width, ``alpha / 2``;
    ``thr``: the evidence of a reflector cell; ``k_cap``: the most bins a cone.

    Returns ``tab`` (n, k_cap) float32, the limits (``tab[c, :nk[c]]``; the rest ``inf``),
    and ``nk``. Cones in parallel, each writing its own row: deterministic."""
    tiles, ends, cells = reflectors
    x0, y0, res = frame
    cx, cy, ctheta, r_free = cones.x, cones.y, cones.theta, cones.r_free
    ny, nx = ev.shape
    n = cx.shape[0]
    gx1 = x0 + nx * res
    gy1 = y0 + ny * res
    tab = np.full((n, k_cap), np.inf, dtype=np.float32)
    px = x0 + (cells[:, 1] + 0.5) * res  # cell centres, tile by tile
    py = y0 + (cells[:, 0] + 0.5) * res
    n_t = tiles.shape[0]
    tx = x0 + (tiles[:, 1] * TILE + 0.5 * TILE) * res  # tile centres
    ty = y0 + (tiles[:, 0] * TILE + 0.5 * TILE) * res
    nk = np.ones(n, dtype=np.int64)
    step = 0.5 * res
    rho = 0.5 * math.sqrt(2.0) * res  # half-diagonal of a cell
    rho_t = 0.5 * math.sqrt(2.0) * TILE * res  # of a tile
    near = 2.0 * res  # cells closer than this (centre) are tested against every bin
    stride = _row_stride(n)
    for i in prange(n):
        c = (i * stride) % n  # scattered: neighbouring cones cost alike
        ax, ay, rf = cx[c], cy[c], r_free[c]
        if not rf > 0.0:
            continue
        far = 0.0
        for qx in (x0, gx1):
            for qy in (y0, gy1):
                far = max(far, math.hypot(qx - ax, qy - ay))
        reach = min(rf + h, far)
        kc = min(k_cap, max(8, int(math.ceil(2.0 * beta * reach / res))))
        nk[c] = kc
        dphi = 2.0 * beta / kc
        j_max = math.floor(reach / step)
        th = ctheta[c]
        ct, st = math.cos(th), math.sin(th)
        ux = np.empty(kc)
        uy = np.empty(kc)
        iux = np.empty(kc)
        iuy = np.empty(kc)
        # the bins' centre directions by rotation (error ~kc * 1e-16 rad)
        ux[0], uy[0] = math.cos(th - beta + 0.5 * dphi), math.sin(th - beta + 0.5 * dphi)
        cd, sd = math.cos(dphi), math.sin(dphi)
        for k in range(1, kc):
            ux[k] = ux[k - 1] * cd - uy[k - 1] * sd
            uy[k] = uy[k - 1] * cd + ux[k - 1] * sd
        for k in range(kc):  # a zero component as 1e-300: the slab test stays finite
            iux[k] = 1.0 / (ux[k] if ux[k] != 0.0 else 1e-300)
            iuy[k] = 1.0 / (uy[k] if uy[k] != 0.0 else 1e-300)
        best = np.full(kc, np.inf)
        keep = np.empty(n_t, dtype=np.bool_)
        s_lo = np.empty(TILE * TILE)
        s_hi = np.empty(TILE * TILE)
        s_d = np.empty(TILE * TILE)
        # wedge edges: a point p is inside iff er x p >= 0 and p x el >= 0
        erx, ery = math.cos(th - beta), math.sin(th - beta)
        elx, ely = math.cos(th + beta), math.sin(th + beta)
        # the reflector cells around the apex (interior ones too: a ray's first sample)
        iy_a = int(math.floor((ay - y0) / res))
        ix_a = int(math.floor((ax - x0) / res))
        for iy in range(max(0, iy_a - _NEAR), min(ny, iy_a + _NEAR + 1)):
            for ix in range(max(0, ix_a - _NEAR), min(nx, ix_a + _NEAR + 1)):
                if ev[iy, ix] >= thr:
                    _project(x0 + ix * res - ax, x0 + (ix + 1) * res - ax,
                             y0 + iy * res - ay, y0 + (iy + 1) * res - ay, res, 0, kc - 1,
                             iux, iuy, j_max, best)  # fmt: skip
        r_t2 = (reach + rho_t) ** 2
        for t in range(n_t):  # branch-free, vectorised: which tiles the cone can see
            tcx, tcy = tx[t] - ax, ty[t] - ay
            keep[t] = (
                (erx * tcy - ery * tcx >= -rho_t) & (tcx * ely - tcy * elx >= -rho_t)
                & (tcx * tcx + tcy * tcy <= r_t2)
            )  # fmt: skip
        for t in range(n_t):
            if not keep[t]:
                continue
            q0, q1 = tiles[t, 2], ends[t]
            m = q1 - q0
            _bins_of_cells(px[q0:q1], py[q0:q1], ax, ay, res, ct, st, beta + 0.5 * dphi,
                           1.0 / dphi, s_lo[:m], s_hi[:m], s_d[:m])  # fmt: skip
            for q in range(m):
                d = s_d[q]
                if d - rho > reach:
                    continue
                iy, ix = cells[q0 + q, 0], cells[q0 + q, 1]
                if d <= near:
                    b_lo, b_hi = 0, kc - 1
                else:
                    b_lo = int(max(0.0, s_lo[q]))
                    b_hi = int(min(kc - 1.0, s_hi[q]))
                if b_lo <= b_hi:
                    _project(x0 + ix * res - ax, x0 + (ix + 1) * res - ax,
                             y0 + iy * res - ay, y0 + (iy + 1) * res - ay, res, b_lo, b_hi,
                             iux, iuy, j_max, best)  # fmt: skip
        for k in range(kc):
            s = best[k]
            if s < np.inf and s - h < rf:
                tab[c, k] = np.float32(s - h)
    return tab, nk
