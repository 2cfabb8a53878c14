"""numba kernels of :mod:`gwsim.paths`: 2D beam tracing of image sources.

Private module. Everything here works on plain float64 arrays in metres:

- ``seg`` (n, 4): reflector segments ``x0, y0, x1, y1``; boundaries have the plate on the
  left of p0 -> p1, welds are internal (both sides wetted), flagged by ``weld`` (n,) bool.
- An image source ``I`` and its *window* ``(a, b)``, a sub-segment of its last reflector,
  define a *beam*: every ray from ``I`` through a point of the window, beyond the window
  line. A beam is exact: its window is the part of the reflector that valid paths reach.
- A ray inside a beam is parametrised by ``u`` in [0, 1], the point ``a + u (b - a)`` of
  the window it passes through (a central projection, so no angle wrap-around).

The beam only prunes; every path reported is re-validated leg by leg (:func:`_validate`),
so a beam that is slightly too wide (``EPS_U``) costs time, never correctness.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__: list[str] = []

# Tolerances (dimensionless parameters along segments, legs and windows).
EPS_LEG = 1e-12  # a crossing closer than this to a leg's end (in leg parameter) is a touch
EPS_U = 1e-9  # windows are widened by this (in window parameter): conservative pruning
EPS_CLIP = 1e-12  # near clip for the source's own beams, relative to the pseudo-window


@njit(cache=True)
def _seg_param(sx, sy, dx, dy, p0x, p0y, p1x, p1y):
    """(t, s) with S + t D = P0 + s (P1 - P0); (inf, inf) when parallel."""
    ex = p1x - p0x
    ey = p1y - p0y
    den = dx * ey - dy * ex
    if den == 0.0:
        return np.inf, np.inf
    qx = p0x - sx
    qy = p0y - sy
    t = (qx * ey - qy * ex) / den
    s = (qx * dy - qy * dx) / den
    return t, s


@njit(cache=True)
def _on_wetted_side(seg, weld, j, x, y):
    """True if (x, y) is strictly on a wetted side of segment j (left for boundaries)."""
    c = (seg[j, 2] - seg[j, 0]) * (y - seg[j, 1]) - (seg[j, 3] - seg[j, 1]) * (x - seg[j, 0])
    if weld[j]:
        return c != 0.0
    return c > 0.0


@njit(cache=True)
def _mirror(seg, j, x, y):
    ex = seg[j, 2] - seg[j, 0]
    ey = seg[j, 3] - seg[j, 1]
    ee = ex * ex + ey * ey
    qx = x - seg[j, 0]
    qy = y - seg[j, 1]
    f = (qx * ex + qy * ey) / ee
    fx = seg[j, 0] + f * ex
    fy = seg[j, 1] + f * ey
    return 2.0 * fx - x, 2.0 * fy - y


@njit(cache=True)
def _blocked(seg, weld, ax, ay, bx, by, ex1, ex2):
    """True if the leg A -> B crosses or touches a boundary segment (except ex1, ex2)."""
    dx = bx - ax
    dy = by - ay
    for j in range(seg.shape[0]):
        if weld[j] or j == ex1 or j == ex2:
            continue
        t, s = _seg_param(ax, ay, dx, dy, seg[j, 0], seg[j, 1], seg[j, 2], seg[j, 3])
        if EPS_LEG < t < 1.0 - EPS_LEG and 0.0 <= s <= 1.0:
            return True
    return False


@njit(cache=True)
def _incidence(seg, j, dx, dy):
    """Angle (rad, 0..pi/2) between direction D and the normal of segment j."""
    ex = seg[j, 2] - seg[j, 0]
    ey = seg[j, 3] - seg[j, 1]
    c = abs(dx * (-ey) + dy * ex) / (np.hypot(ex, ey) * np.hypot(dx, dy))
    if c > 1.0:
        c = 1.0
    return np.arccos(c)


@njit(cache=True)
def _leg_crossings(seg, weld, ax, ay, bx, by, ex1, ex2, c_seg, c_ang, nc):
    """Append the welds crossed by leg A -> B (ordered from A) to c_seg/c_ang; new count."""
    dx = bx - ax
    dy = by - ay
    start = nc
    for j in range(seg.shape[0]):
        if not weld[j] or j == ex1 or j == ex2:
            continue
        t, s = _seg_param(ax, ay, dx, dy, seg[j, 0], seg[j, 1], seg[j, 2], seg[j, 3])
        if EPS_LEG < t < 1.0 - EPS_LEG and 0.0 <= s <= 1.0:
            c_seg[nc] = j
            c_ang[nc] = t  # sort key for now
            nc += 1
    # insertion sort by t, then replace the key by the incidence angle
    for i in range(start + 1, nc):
        k = i
        while k > start and c_ang[k - 1] > c_ang[k]:
            c_ang[k - 1], c_ang[k] = c_ang[k], c_ang[k - 1]
            c_seg[k - 1], c_seg[k] = c_seg[k], c_seg[k - 1]
            k -= 1
    for i in range(start, nc):
        c_ang[i] = _incidence(seg, c_seg[i], dx, dy)
    return nc


@njit(cache=True)
def _visible(sx, sy, wax, way, wbx, wby, near, excl, seg, weld, cov, bu, lastrec, oj, oa, ob):
    """Visible reflector pieces inside the beam from S through window (wa, wb).

    Fills ``oj`` (segment), ``oa``/``ob`` (window parameters u of the piece) and returns
    the count. Boundaries occlude; welds are transparent but reported where they lie in
    front of the first boundary. Back-facing boundaries occlude but are not reported.
    ``near``: only the part beyond the window line counts (an image's beam); otherwise
    everything in front of S (the source's own pseudo-windows).
    """
    n = seg.shape[0]
    ex = wbx - wax
    ey = wby - way
    ee = ex * ex + ey * ey
    nx = -ey
    ny = ex
    d = (wax - sx) * nx + (way - sy) * ny
    if d < 0.0:
        nx = -nx
        ny = -ny
        d = -d
    if d <= 0.0 or ee == 0.0:
        return 0
    hcut = d if near else d * EPS_CLIP
    bu[0] = 0.0
    bu[1] = 1.0
    m = 2
    for j in range(n):
        cov[j, 0] = 1.0
        cov[j, 1] = 0.0
        lastrec[j] = -1
        if j == excl:
            continue
        p0x = seg[j, 0]
        p0y = seg[j, 1]
        p1x = seg[j, 2]
        p1y = seg[j, 3]
        h0 = (p0x - sx) * nx + (p0y - sy) * ny - hcut
        h1 = (p1x - sx) * nx + (p1y - sy) * ny - hcut
        if h0 <= 0.0 and h1 <= 0.0:
            continue
        if h0 < 0.0:
            f = h0 / (h0 - h1)
            p0x = p0x + f * (p1x - p0x)
            p0y = p0y + f * (p1y - p0y)
        elif h1 < 0.0:
            f = h1 / (h1 - h0)
            p1x = p1x + f * (p0x - p1x)
            p1y = p1y + f * (p0y - p1y)
        hp0 = (p0x - sx) * nx + (p0y - sy) * ny
        hp1 = (p1x - sx) * nx + (p1y - sy) * ny
        u0 = ((sx + (p0x - sx) * d / hp0 - wax) * ex + (sy + (p0y - sy) * d / hp0 - way) * ey) / ee
        u1 = ((sx + (p1x - sx) * d / hp1 - wax) * ex + (sy + (p1y - sy) * d / hp1 - way) * ey) / ee
        ua = min(u0, u1)
        ub = max(u0, u1)
        if ub <= 0.0 or ua >= 1.0:
            continue
        ua = max(ua, 0.0)
        ub = min(ub, 1.0)
        if ub <= ua:
            continue
        cov[j, 0] = ua
        cov[j, 1] = ub
        bu[m] = ua
        bu[m + 1] = ub
        m += 2
    bs = bu  # insertion sort of the breakpoints in place (m is small, no allocation)
    for i in range(1, m):
        x = bs[i]
        k = i
        while k > 0 and bs[k - 1] > x:
            bs[k] = bs[k - 1]
            k -= 1
        bs[k] = x
    nout = 0
    for i in range(m - 1):
        a = bs[i]
        b = bs[i + 1]
        if b <= a:
            continue
        um = 0.5 * (a + b)
        dx = wax + um * ex - sx
        dy = way + um * ey - sy
        best = -1
        tb = np.inf
        for j in range(n):
            if weld[j] or not (cov[j, 0] <= um <= cov[j, 1]):
                continue
            t, s = _seg_param(sx, sy, dx, dy, seg[j, 0], seg[j, 1], seg[j, 2], seg[j, 3])
            if 0.0 < t < tb:
                tb = t
                best = j
        for j in range(n):
            is_best = j == best
            if not is_best:
                if not weld[j] or not (cov[j, 0] <= um <= cov[j, 1]):
                    continue
                t, s = _seg_param(sx, sy, dx, dy, seg[j, 0], seg[j, 1], seg[j, 2], seg[j, 3])
                if not (0.0 < t < tb):
                    continue
            if not _on_wetted_side(seg, weld, j, sx, sy):
                continue
            r = lastrec[j]
            if r >= 0 and ob[r] == a:
                ob[r] = b
            else:
                oj[nout] = j
                oa[nout] = a
                ob[nout] = b
                lastrec[j] = nout
                nout += 1
    return nout


@njit(cache=True)
def _validate(seg, weld, chain_seg, chain_img, k, rx, ry, hits, c_seg, c_ang, c_cnt):
    """Check the path source -> r_1 .. r_k -> R leg by leg; fill hits and crossings.

    ``chain_seg[1..k]`` are the reflectors, ``chain_img[i]`` the image of the source in
    r_1..r_i (``chain_img[0]`` the source). On success ``hits[0] = source``,
    ``hits[1..k]`` the reflection points, ``hits[k+1] = R``; ``c_cnt[i]`` is the number
    of weld crossings on leg i (hits[i] -> hits[i+1]), listed in order in c_seg/c_ang.
    """
    qx = rx
    qy = ry
    hits[k + 1, 0] = rx
    hits[k + 1, 1] = ry
    for i in range(k, 0, -1):
        j = chain_seg[i]
        ix = chain_img[i, 0]
        iy = chain_img[i, 1]
        if not _on_wetted_side(seg, weld, j, chain_img[i - 1, 0], chain_img[i - 1, 1]):
            return False
        t, s = _seg_param(ix, iy, qx - ix, qy - iy, seg[j, 0], seg[j, 1], seg[j, 2], seg[j, 3])
        if not (0.0 <= s <= 1.0 and 0.0 < t < 1.0):
            return False
        hx = ix + t * (qx - ix)
        hy = iy + t * (qy - iy)
        nxt = chain_seg[i + 1] if i < k else -1
        if _blocked(seg, weld, hx, hy, qx, qy, j, nxt):
            return False
        hits[i, 0] = hx
        hits[i, 1] = hy
        qx = hx
        qy = hy
    hits[0, 0] = chain_img[0, 0]
    hits[0, 1] = chain_img[0, 1]
    first = chain_seg[1] if k >= 1 else -1
    if _blocked(seg, weld, hits[0, 0], hits[0, 1], qx, qy, first, -1):
        return False
    nc = 0
    for i in range(k + 1):
        e1 = chain_seg[i] if i >= 1 else -1
        e2 = chain_seg[i + 1] if i < k else -1
        before = nc
        nc = _leg_crossings(
            seg,
            weld,
            hits[i, 0],
            hits[i, 1],
            hits[i + 1, 0],
            hits[i + 1, 1],
            e1,
            e2,
            c_seg,
            c_ang,
            nc,
        )
        c_cnt[i] = nc - before
    return True


@njit(cache=True)
def _grow_rows(a, cap):
    """Copy of the 2D array ``a`` (any dtype) with room for ``cap`` rows."""
    b = np.empty((cap, a.shape[1]), dtype=a.dtype)
    b[: a.shape[0]] = a
    return b


@njit(cache=True)
def _grow_1(a, cap):
    """Copy of the 1D array ``a`` (any dtype) with room for ``cap`` elements."""
    b = np.empty(cap, dtype=a.dtype)
    b[: a.shape[0]] = a
    return b


@njit(cache=True)
def _room_paths(P_i, P_f, C_s, C_a, npth, ncr, kcr):
    """Path and crossing arrays with room for one more path and kcr crossings (grown by
    doubling)."""
    if npth == P_i.shape[0]:
        P_i = _grow_rows(P_i, 2 * npth)
        P_f = _grow_rows(P_f, 2 * npth)
    if ncr + kcr > C_s.shape[0]:
        C_s = _grow_1(C_s, 2 * (ncr + kcr))
        C_a = _grow_1(C_a, 2 * (ncr + kcr))
    return P_i, P_f, C_s, C_a


@njit(cache=True)
def _room(P_i, P_f, R_s, R_a, C_s, C_a, npth, nref, kref, ncr, kcr):
    """Output arrays with room for one more path, kref reflectors and kcr crossings."""
    P_i, P_f, C_s, C_a = _room_paths(P_i, P_f, C_s, C_a, npth, ncr, kcr)
    if nref + kref > R_s.shape[0]:
        R_s = _grow_1(R_s, 2 * (nref + kref))
        R_a = _grow_1(R_a, 2 * (nref + kref))
    return P_i, P_f, R_s, R_a, C_s, C_a


@njit(cache=True)
def _put_row(P, k, a0, a1, a2, a3, a4, a5, a6, a7):
    """Row ``k`` of the 8-column path table ``P`` (``p_int`` or ``p_flt``, see
    :func:`trace_kernel`) set to ``a0 .. a7``."""
    P[k, 0] = a0
    P[k, 1] = a1
    P[k, 2] = a2
    P[k, 3] = a3
    P[k, 4] = a4
    P[k, 5] = a5
    P[k, 6] = a6
    P[k, 7] = a7


@njit(cache=True)
def _push_children(
    seg,
    rec,
    max_length,
    ix,
    iy,
    wax,
    way,
    wbx,
    wby,
    depth,
    parent,
    cnt,
    oj,
    oa,
    ob,
    nf,
    ni,
    stack,
    nnodes,
    sp,
):
    """Push one child node per visible piece (oj, oa, ob) of the beam from I via (wa, wb).

    The child's image is I mirrored in the piece's segment, its window the piece widened
    by EPS_U. Children whose image is farther than ``max_length`` from every receiver are
    pruned: any path through them is at least that long (triangle inequality on the
    unfolded path). Returns the (possibly grown) node arrays and counters.
    """
    ex = wbx - wax
    ey = wby - way
    m = rec.shape[0]
    for i in range(cnt):
        j = oj[i]
        ua = max(oa[i] - EPS_U, 0.0)
        ub = min(ob[i] + EPS_U, 1.0)
        cx, cy = _mirror(seg, j, ix, iy)
        dmin = np.inf
        for r in range(m):
            dmin = min(dmin, np.hypot(rec[r, 0] - cx, rec[r, 1] - cy))
        if dmin > max_length:
            continue
        _, sa = _seg_param(
            ix,
            iy,
            wax + ua * ex - ix,
            way + ua * ey - iy,
            seg[j, 0],
            seg[j, 1],
            seg[j, 2],
            seg[j, 3],
        )
        _, sb = _seg_param(
            ix,
            iy,
            wax + ub * ex - ix,
            way + ub * ey - iy,
            seg[j, 0],
            seg[j, 1],
            seg[j, 2],
            seg[j, 3],
        )
        sa = min(max(sa, 0.0), 1.0)
        sb = min(max(sb, 0.0), 1.0)
        if sa == sb:
            continue
        if nnodes == nf.shape[0]:
            cap = 2 * nf.shape[0]
            nf = _grow_rows(nf, cap)
            ni = _grow_rows(ni, cap)
            st2 = np.empty(cap, dtype=np.int64)
            st2[:sp] = stack[:sp]
            stack = st2
        gx = seg[j, 2] - seg[j, 0]
        gy = seg[j, 3] - seg[j, 1]
        nf[nnodes, 0] = cx
        nf[nnodes, 1] = cy
        nf[nnodes, 2] = seg[j, 0] + sa * gx
        nf[nnodes, 3] = seg[j, 1] + sa * gy
        nf[nnodes, 4] = seg[j, 0] + sb * gx
        nf[nnodes, 5] = seg[j, 1] + sb * gy
        ni[nnodes, 0] = j
        ni[nnodes, 1] = depth + 1
        ni[nnodes, 2] = parent
        stack[sp] = nnodes
        sp += 1
        nnodes += 1
    return nf, ni, stack, nnodes, sp


@njit(cache=True)
def trace_kernel(seg, weld, vtx, vtx_face, vtx_n, src, rec, max_order, max_length, diffraction):
    """Every valid path from ``src`` to each of ``rec``; flat arrays (see gwsim.paths).

    Returns ``(p_int, p_flt, r_seg, r_inc, c_seg, c_ang, n_beams)`` where per path
    ``p_int = [receiver, kind (0 direct, 1 reflection, 2 diffraction), order,
    ref_offset, n_refs, cross_offset, n_cross, vertex]`` and
    ``p_flt = [length, departure, arrival, phi_in, phi_out, wedge_n, r_in, r_out]``.
    """
    n = seg.shape[0]
    m = rec.shape[0]
    sx = src[0]
    sy = src[1]
    kmax = max(max_order, 1)
    # outputs
    # outputs, grown by doubling (see _room)
    P_i = np.empty((64, 8), dtype=np.int64)
    P_f = np.empty((64, 8))
    R_s = np.empty(256, dtype=np.int64)
    R_a = np.empty(256)
    C_s = np.empty(64, dtype=np.int64)
    C_a = np.empty(64)
    npth = 0
    nref = 0
    ncr = 0
    # scratch
    hits = np.empty((kmax + 2, 2))
    c_seg = np.empty((kmax + 1) * n + 1, dtype=np.int64)
    c_ang = np.empty((kmax + 1) * n + 1)
    c_cnt = np.empty(kmax + 1, dtype=np.int64)
    chain_seg = np.full(kmax + 2, -1, dtype=np.int64)
    chain_img = np.empty((kmax + 1, 2))
    chain_img[0, 0] = sx
    chain_img[0, 1] = sy
    cov = np.empty((n, 2))
    bu = np.empty(2 * n + 2)
    lastrec = np.empty(n, dtype=np.int64)
    cap_out = (2 * n + 2) * (n + 1)
    oj = np.empty(cap_out, dtype=np.int64)
    oa = np.empty(cap_out)
    ob = np.empty(cap_out)

    # ---- order 0: direct path
    for r in range(m):
        rx = rec[r, 0]
        ry = rec[r, 1]
        length = np.hypot(rx - sx, ry - sy)
        if length > max_length or length == 0.0:
            continue
        if _blocked(seg, weld, sx, sy, rx, ry, -1, -1):
            continue
        nc = _leg_crossings(seg, weld, sx, sy, rx, ry, -1, -1, c_seg, c_ang, 0)
        ang = np.arctan2(ry - sy, rx - sx)
        P_i, P_f, R_s, R_a, C_s, C_a = _room(P_i, P_f, R_s, R_a, C_s, C_a, npth, nref, 0, ncr, nc)
        _put_row(P_i, npth, r, 0, 0, nref, 0, ncr, nc, -1)
        _put_row(P_f, npth, length, ang, ang, np.nan, np.nan, np.nan, np.nan, np.nan)
        npth += 1
        C_s[ncr : ncr + nc] = c_seg[:nc]
        C_a[ncr : ncr + nc] = c_ang[:nc]
        ncr += nc

    # ---- first-order diffraction at reflex vertices
    if diffraction:
        for v in range(vtx.shape[0]):
            vx = vtx[v, 0]
            vy = vtx[v, 1]
            f0 = vtx_face[v, 0]
            fn = vtx_face[v, 1]
            r_in = np.hypot(vx - sx, vy - sy)
            if r_in == 0.0 or r_in > max_length:
                continue
            if _blocked(seg, weld, sx, sy, vx, vy, f0, fn):
                continue
            # 0-face direction: along face f0 away from the vertex
            a0 = np.arctan2(seg[f0, 3] - seg[f0, 1], seg[f0, 2] - seg[f0, 0])
            wedge = vtx_n[v] * np.pi
            phi_in = (np.arctan2(sy - vy, sx - vx) - a0) % (2.0 * np.pi)
            if not (0.0 < phi_in < wedge):
                continue
            n_in = _leg_crossings(seg, weld, sx, sy, vx, vy, -1, -1, c_seg, c_ang, 0)
            for r in range(m):
                rx = rec[r, 0]
                ry = rec[r, 1]
                r_out = np.hypot(rx - vx, ry - vy)
                if r_out == 0.0 or r_in + r_out > max_length:
                    continue
                if _blocked(seg, weld, vx, vy, rx, ry, f0, fn):
                    continue
                phi_out = (np.arctan2(ry - vy, rx - vx) - a0) % (2.0 * np.pi)
                if not (0.0 < phi_out < wedge):
                    continue
                nc = _leg_crossings(seg, weld, vx, vy, rx, ry, -1, -1, c_seg, c_ang, n_in)
                P_i, P_f, R_s, R_a, C_s, C_a = _room(
                    P_i, P_f, R_s, R_a, C_s, C_a, npth, nref, 2, ncr, nc
                )
                _put_row(P_i, npth, r, 2, 0, nref, 2, ncr, nc, v)
                _put_row(
                    P_f,
                    npth,
                    r_in + r_out,
                    np.arctan2(vy - sy, vx - sx),
                    np.arctan2(ry - vy, rx - vx),
                    phi_in,
                    phi_out,
                    vtx_n[v],
                    r_in,
                    r_out,
                )
                npth += 1
                R_s[nref] = f0
                R_s[nref + 1] = fn
                R_a[nref] = np.nan
                R_a[nref + 1] = np.nan
                nref += 2
                C_s[ncr : ncr + nc] = c_seg[:nc]
                C_a[ncr : ncr + nc] = c_ang[:nc]
                ncr += nc

    # ---- reflections: depth-first beam tracing
    nnodes = 0
    if max_order >= 1:
        cap = 1024
        nf = np.empty((cap, 6))  # image x, y, window ax, ay, bx, by
        ni = np.empty((cap, 3), dtype=np.int64)  # segment, depth, parent
        nnodes = 0
        stack = np.empty(cap, dtype=np.int64)
        sp = 0
        # the source's own beams: four pseudo-windows on a square around it
        c0 = np.array([1.0, 1.0, -1.0, -1.0, 1.0])
        c1 = np.array([-1.0, 1.0, 1.0, -1.0, -1.0])
        for q in range(4):
            wax = sx + c0[q]
            way = sy + c1[q]
            wbx = sx + c0[q + 1]
            wby = sy + c1[q + 1]
            cnt = _visible(
                sx, sy, wax, way, wbx, wby, False, -1, seg, weld, cov, bu, lastrec, oj, oa, ob
            )
            nf, ni, stack, nnodes, sp = _push_children(
                seg,
                rec,
                max_length,
                sx,
                sy,
                wax,
                way,
                wbx,
                wby,
                0,
                -1,
                cnt,
                oj,
                oa,
                ob,
                nf,
                ni,
                stack,
                nnodes,
                sp,
            )
        while sp > 0:
            sp -= 1
            node = stack[sp]
            ix = nf[node, 0]
            iy = nf[node, 1]
            wax = nf[node, 2]
            way = nf[node, 3]
            wbx = nf[node, 4]
            wby = nf[node, 5]
            j0 = ni[node, 0]
            depth = ni[node, 1]
            # the chain of this node (reflectors and images), root first
            p = node
            for lvl in range(depth, 0, -1):
                chain_seg[lvl] = ni[p, 0]
                chain_img[lvl, 0] = nf[p, 0]
                chain_img[lvl, 1] = nf[p, 1]
                p = ni[p, 2]
            chain_seg[depth + 1] = -1
            # receivers in the beam
            ex = wbx - wax
            ey = wby - way
            ee = ex * ex + ey * ey
            bnx = -ey
            bny = ex
            d = (wax - ix) * bnx + (way - iy) * bny
            if d < 0.0:
                bnx = -bnx
                bny = -bny
                d = -d
            for r in range(m):
                rx = rec[r, 0]
                ry = rec[r, 1]
                length = np.hypot(rx - ix, ry - iy)
                if length > max_length:
                    continue
                h = (rx - ix) * bnx + (ry - iy) * bny
                if h <= d:
                    continue
                u = ((ix + (rx - ix) * d / h - wax) * ex + (iy + (ry - iy) * d / h - way) * ey) / ee
                if u < -EPS_U or u > 1.0 + EPS_U:
                    continue
                if not _validate(
                    seg, weld, chain_seg, chain_img, depth, rx, ry, hits, c_seg, c_ang, c_cnt
                ):
                    continue
                nc = 0
                for i in range(depth + 1):
                    nc += c_cnt[i]
                P_i, P_f, R_s, R_a, C_s, C_a = _room(
                    P_i, P_f, R_s, R_a, C_s, C_a, npth, nref, depth, ncr, nc
                )
                _put_row(P_i, npth, r, 1, depth, nref, depth, ncr, nc, -1)
                _put_row(
                    P_f,
                    npth,
                    length,
                    np.arctan2(hits[1, 1] - sy, hits[1, 0] - sx),
                    np.arctan2(ry - hits[depth, 1], rx - hits[depth, 0]),
                    np.nan,
                    np.nan,
                    np.nan,
                    np.nan,
                    np.nan,
                )
                npth += 1
                for i in range(1, depth + 1):
                    R_s[nref] = chain_seg[i]
                    R_a[nref] = _incidence(
                        seg, chain_seg[i], hits[i, 0] - hits[i - 1, 0], hits[i, 1] - hits[i - 1, 1]
                    )
                    nref += 1
                C_s[ncr : ncr + nc] = c_seg[:nc]
                C_a[ncr : ncr + nc] = c_ang[:nc]
                ncr += nc
            if depth >= max_order:
                continue
            # children: reflectors visible through this node's window
            cnt = _visible(
                ix, iy, wax, way, wbx, wby, True, j0, seg, weld, cov, bu, lastrec, oj, oa, ob
            )
            nf, ni, stack, nnodes, sp = _push_children(
                seg,
                rec,
                max_length,
                ix,
                iy,
                wax,
                way,
                wbx,
                wby,
                depth,
                node,
                cnt,
                oj,
                oa,
                ob,
                nf,
                ni,
                stack,
                nnodes,
                sp,
            )

    return (
        P_i[:npth].copy(),
        P_f[:npth].copy(),
        R_s[:nref].copy(),
        R_a[:nref].copy(),
        C_s[:ncr].copy(),
        C_a[:ncr].copy(),
        nnodes,
    )
