"""Compiled cone kernel (numba): the inverse sensor model applied to the cells of cones.

Each cone visits only its own cells: on the rows of its free sector it computes the column
span of the wedge ``|phi| <= beta`` intersected with the disc of the free radius and trims
it to the exact free cells (float64 tests); on the rows of its occupied bands it tests the
cells of each band. Two passes per row:

1. free cells, a branch-free loop that LLVM vectorises: for ``beta <= 22.5 deg`` in
   float32 (Cephes ``atanf`` of ``|v| / u`` in the beam frame, 512-bit vectors, the
   hardware reciprocal estimate with a Newton step for the division, fused multiply-adds),
   otherwise in float64 (Cephes ``atan``, written out so that it vectorises);
2. the occupied bands ``|r - z_k| < alpha / 2`` (a few cells per row), one branch-free
   loop per column run: which cells in float64 (the tests of the free pass), their
   increment ``l_occ exp(-phi^2 / (2 sigma^2))`` of
   :func:`ogm.sensor_model.inverse_sensor_model` in float32 (Cephes ``atanf``/``expf``,
   ~1e-7 relative).

Rows of one cone are independent (a cone updates each cell at most once), so they run in
``prange``; every row applies the cones in order. The result is bit-identical for any
thread count.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.extending import intrinsic

__all__ = ["apply_cones", "occupied_evidence"]

_T3P8 = 2.41421356237309504880
_MOREBITS = 6.123233995736765886130e-17
_P0, _P1, _P2, _P3, _P4 = (
    -8.750608600031904122785e-1,
    -1.615753718733365076637e1,
    -7.500855792314704667340e1,
    -1.228866684490136173410e2,
    -6.485021904942025371773e1,
)
#: Cephes ``atanf`` (single precision, |x| <= tan(pi/8))
_F0, _F1, _F2, _F3 = (
    np.float32(8.05374449538e-2),
    np.float32(-1.38776856032e-1),
    np.float32(1.99777106478e-1),
    np.float32(-3.33329491539e-1),
)
_TAN_PI_8 = 0.41421356237309503
_Q0, _Q1, _Q2, _Q3, _Q4 = (
    2.485846490142306297962e1,
    1.650270098316988542046e2,
    4.328810604912902668951e2,
    4.853903996359136964868e2,
    1.945506571482613964425e2,
)

#: log2(e)
_LOG2E = 1.4426950408889634073599
#: Cephes ``expf`` polynomial
_G0, _G1, _G2, _G3, _G4, _G5 = (
    np.float32(1.9875691500e-4),
    np.float32(1.3981999507e-3),
    np.float32(8.3334519073e-3),
    np.float32(4.1665795894e-2),
    np.float32(1.6666665459e-1),
    np.float32(5.0000001201e-1),
)

#: fastmath flags of the float32 free loops: fused multiply-adds (``contract``) and the
#: reciprocal estimate for the division (``arcp``, ``afn``, and ``ninf``, which LLVM
#: requires for it: every value in these loops is finite, the shadow limits too, see
#: :func:`apply_cones`). No flag that reorders sums or assumes away NaNs.
_FAST32 = {"contract", "arcp", "afn", "ninf"}
#: Largest float32, the shadow limit of an unblocked bin inside the float32 loops.
_F32_MAX = float(np.finfo(np.float32).max)


@intrinsic
def _simd_hints(typingctx):  # type: ignore[no-untyped-def, unused-ignore]
    """LLVM attributes of the calling function (call it first; every array argument of
    the caller must be a distinct buffer): prefer 512-bit vectors (LLVM's default on
    AVX-512 CPUs is 256 bits; the float32 free loop is bound by the latency of its
    dependency chain, so twice the lanes per instruction is ~1.5x), the hardware
    reciprocal estimate with one Newton step for vector float32 division (relative error
    ~1e-9 instead of 0.5 ulp), ``noalias`` pointer arguments (so that the gather of the
    shadow limits vectorises: the row and the limits cannot overlap), and ``noinline`` so
    that the attributes stay with the loop. Attributes a CPU does not support are ignored
    by LLVM; if llvmlite ever refuses them, the loop is compiled without them (same
    results up to float32 rounding)."""

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def, unused-ignore]
        fn = builder.function
        try:
            fn.attributes.add("noinline")
            for a in (
                '"prefer-vector-width"="512"',
                '"min-legal-vector-width"="512"',
                '"reciprocal-estimates"="vec-divf:1"',
            ):
                set.add(fn.attributes, a)  # llvmlite validates only its enum attributes
            for arg in fn.args[2:]:  # after numba's return and exception pointers
                if arg.type.is_pointer:
                    arg.add_attribute("noalias")
        except Exception:  # pragma: no cover - other llvmlite versions
            pass
        return context.get_dummy_value()

    return types.none(), codegen


@njit(cache=True, inline="always", error_model="numpy")
def _atan_pos(x: float) -> float:
    """Cephes ``atan`` for x >= 0, branch-free (selects), double precision."""
    big = x > _T3P8
    mid = x > 0.66
    xr = -1.0 / x if big else ((x - 1.0) / (x + 1.0) if mid else x)
    y = math.pi / 2 if big else (math.pi / 4 if mid else 0.0)
    extra = _MOREBITS if big else (0.5 * _MOREBITS if mid else 0.0)
    z = xr * xr
    p = (((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4
    q = ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4
    return y + (xr * (z * p / q) + xr + extra)


@njit(cache=True, inline="always", error_model="numpy")
def _wrap(a: float) -> float:
    w = a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))
    return w


@njit(cache=True, inline="always", error_model="numpy")
def _span(
    dy: float,
    radius: float,
    u1x: float,
    u1y: float,
    u2x: float,
    u2y: float,
) -> tuple[float, float]:
    """x-interval (relative to the apex) of wedge and disc on a line at height dy."""
    if abs(dy) > radius:
        return 1.0, -1.0
    h = math.sqrt(radius * radius - dy * dy)
    lo, hi = -h, h
    # left of the ray at theta - beta: u1x*dy - u1y*dx >= 0
    if u1y > 0.0:
        hi = min(hi, u1x * dy / u1y)
    elif u1y < 0.0:
        lo = max(lo, u1x * dy / u1y)
    elif u1x * dy < 0.0:
        return 1.0, -1.0
    # right of the ray at theta + beta: u2x*dy - u2y*dx <= 0
    if u2y > 0.0:
        lo = max(lo, u2x * dy / u2y)
    elif u2y < 0.0:
        hi = min(hi, u2x * dy / u2y)
    elif u2x * dy > 0.0:
        return 1.0, -1.0
    return lo, hi


@njit(cache=True, inline="always", error_model="numpy")
def _atan_small(x: float) -> float:
    """Cephes ``atan`` for 0 <= x <= 0.66 (no range reduction), double precision."""
    z = x * x
    p = (((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4
    q = ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4
    return x * (z * p / q) + x


@njit(cache=True, inline="always", error_model="numpy")
def _is_free(
    ix: int, x0: float, res: float, ax: float, dy: float, ct: float, st: float, tanb: float,
    r_free: float,
) -> bool:  # fmt: skip
    """Exact free-pass test of one cell: inside the wedge, 0 < r <= r_free."""
    dx = x0 + (ix + 0.5) * res - ax
    r = math.sqrt(dx * dx + dy * dy)
    u = dx * ct + dy * st
    v = abs(dy * ct - dx * st)
    return u > 0.0 and v <= u * tanb and r <= r_free


@njit(cache=True, inline="always", error_model="numpy")
def _dx(ix: int, x0: float, res: float, ax: float) -> float:
    """x of the centre of column ix relative to the apex (the one formula for it)."""
    return x0 + (ix + 0.5) * res - ax


@njit(cache=True, inline="always", error_model="numpy")
def _r(dx: float, dy: float) -> float:
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True, error_model="numpy")
def _free_run_small(
    row: np.ndarray, c0: int, c1: int, x0: float, res: float, ax: float, dy: float,
    ct: float, st: float, beta: float, z_max: float, l_free: float, l0: float,
    lmin: float, lmax: float,
) -> None:  # fmt: skip
    """Free increments on row[c0:c1+1], every cell known free; tan(beta) <= 0.66."""
    a = -0.5 * l_free
    ib = 1.0 / beta
    iz = 1.0 / z_max
    seg = row[c0 : c1 + 1]  # a 0-based view: no negative-index wraparound, so LLVM vectorises
    for k in range(seg.shape[0]):
        dx = x0 + (c0 + k + 0.5) * res - ax
        r = math.sqrt(dx * dx + dy * dy)
        u = dx * ct + dy * st
        w = dy * ct - dx * st
        aphi = _atan_small((w if w >= 0.0 else -w) / u)
        inc = a * ((z_max - r) * iz + (beta - aphi) * ib)
        x = float(seg[k]) + inc - l0
        x = lmin if x < lmin else x
        seg[k] = np.float32(lmax if x > lmax else x)


@njit(cache=True, fastmath=_FAST32, error_model="numpy")
def _free_run_f32(
    row: np.ndarray, c0: int, c1: int, dx0: np.float32, rs: np.float32, dy: np.float32,
    ct: np.float32, st: np.float32, k0: np.float32, kr: np.float32, kp: np.float32,
    lo: np.float32, hi: np.float32,
) -> None:  # fmt: skip
    """Free increments on row[c0:c1+1] in float32 (all arguments float32), every cell
    known free, for tan(beta) <= tan(pi/8): Cephes ``atanf`` polynomial (relative error
    ~2e-7). Which cells are free is decided in float64 before; only the increment is
    float32: ``l + k0 + kr r + kp |phi|`` clamped to ``[lo, hi]`` (see :func:`_free_plain`).
    Cell k's x relative to the apex is ``dx0 + k rs``."""
    _simd_hints()  # type: ignore[call-arg]
    dy2 = dy * dy
    dyst = dy * st
    dyct = dy * ct
    seg = row[c0 : c1 + 1]  # 0-based view: no wraparound test, so LLVM vectorises
    for k in range(np.int32(seg.shape[0])):  # int32: one conversion a vector, not two
        dx = dx0 + np.float32(k) * rs
        r = np.sqrt(dx * dx + dy2)
        u = dx * ct + dyst
        w = dyct - dx * st
        x = (w if w >= np.float32(0.0) else -w) / u
        z = x * x
        aphi = x + (x * z) * (_F3 + z * (_F2 + z * (_F1 + z * _F0)))
        v = seg[k] + (k0 + kr * r + kp * aphi)
        v = lo if v < lo else v
        seg[k] = hi if v > hi else v


@njit(cache=True, error_model="numpy")
def _free_run(
    row: np.ndarray, c0: int, c1: int, x0: float, res: float, ax: float, dy: float,
    ct: float, st: float, beta: float, z_max: float, l_free: float, l0: float,
    lmin: float, lmax: float,
) -> None:  # fmt: skip
    """As :func:`_free_run_small` for any beta < pi/2 (range-reduced atan)."""
    a = -0.5 * l_free
    ib = 1.0 / beta
    iz = 1.0 / z_max
    seg = row[c0 : c1 + 1]  # a 0-based view: no negative-index wraparound, so LLVM vectorises
    for k in range(seg.shape[0]):
        dx = x0 + (c0 + k + 0.5) * res - ax
        r = math.sqrt(dx * dx + dy * dy)
        u = dx * ct + dy * st
        w = dy * ct - dx * st
        aphi = _atan_pos((w if w >= 0.0 else -w) / u)
        inc = a * ((z_max - r) * iz + (beta - aphi) * ib)
        x = float(seg[k]) + inc - l0
        x = lmin if x < lmin else x
        seg[k] = np.float32(lmax if x > lmax else x)


@njit(cache=True, error_model="numpy")
def _free_plain(
    row: np.ndarray, c0: int, c1: int, x0: float, res: float, ax: float, dy: float,
    ct: float, st: float, beta: float, tanb: float, z_max: float, l_free: float, l0: float,
    lmin: float, lmax: float,
) -> None:  # fmt: skip
    """Free increments on the cells c0..c1 of a row, all known free."""
    if tanb <= _TAN_PI_8:
        # l + a ((z_max - r) / z_max + (beta - |phi|) / beta) - l0, a = -l_free / 2,
        # = l + (2 a - l0) - (a / z_max) r - (a / beta) |phi|
        a = -0.5 * l_free
        _free_run_f32(
            row, c0, c1, np.float32(_dx(c0, x0, res, ax)), np.float32(res), np.float32(dy),
            np.float32(ct), np.float32(st), np.float32(2.0 * a - l0), np.float32(-a / z_max),
            np.float32(-a / beta), np.float32(lmin), np.float32(lmax),
        )  # fmt: skip
    elif tanb <= 0.66:
        _free_run_small(row, c0, c1, x0, res, ax, dy, ct, st, beta, z_max, l_free, l0,
                        lmin, lmax)  # fmt: skip
    else:
        _free_run(row, c0, c1, x0, res, ax, dy, ct, st, beta, z_max, l_free, l0, lmin, lmax)


@njit(cache=True, fastmath=_FAST32, error_model="numpy")
def _free_run_f32_sh(
    row: np.ndarray, c0: int, c1: int, dx0: np.float32, rs: np.float32, dy: np.float32,
    ct: np.float32, st: np.float32, k0: np.float32, kr: np.float32, kp: np.float32,
    lo: np.float32, hi: np.float32, b: np.float32, kb: np.float32, rb: np.ndarray,
) -> int:  # fmt: skip
    """As :func:`_free_run_f32`, but a cell is updated only if ``r <= rb[bin]``, the
    shadow limit of the ray bin of its angle phi (``rb.size`` bins of equal width across
    ``[-b, b]``, ``kb = rb.size / (2 b)``; phi from the same float32 ``atanf``).
    Branch-free (a select and a gather). ``rb`` finite (``_F32_MAX`` for unblocked bins).
    Returns the cells updated.

    Every lane is 32 bits wide (the counter, the bin index, the count), so that LLVM
    runs 16 cells a 512-bit vector with a dword gather: one 64-bit value in the loop
    halves that to 8 (numba adds two int32 in int64, hence the explicit ``np.int32(cnt
    + ...)``; an index not known to be below 2^31 is gathered with 64-bit offsets, hence
    the mask, a no-op). That took this loop from 8 to 16 cells a vector (1.2x for the
    shadowed update, one thread); it also changes the float32 rounding of its division
    from ``vrcpps`` (ymm) to ``vrcp14ps`` (zmm), the one :func:`_free_run_f32` uses,
    so that free cells are computed alike on both paths (paper-fea-plate-v1: 3637 of
    1.4e6 cells change, by at most 3.6e-7; the updated cells are the same)."""
    _simd_hints()  # type: ignore[call-arg]
    dy2 = dy * dy
    dyst = dy * st
    dyct = dy * ct
    last = np.uint32(rb.shape[0] - 1)
    seg = row[c0 : c1 + 1]
    cnt = np.int32(0)
    for k in range(np.int32(seg.shape[0])):
        dx = dx0 + np.float32(k) * rs
        r = np.sqrt(dx * dx + dy2)
        u = dx * ct + dyst
        w = dyct - dx * st
        x = (w if w >= np.float32(0.0) else -w) / u
        z = x * x
        aphi = x + (x * z) * (_F3 + z * (_F2 + z * (_F1 + z * _F0)))
        phi = aphi if w >= np.float32(0.0) else -aphi
        t = (phi + b) * kb
        bi = np.uint32(t if t > np.float32(0.0) else np.float32(0.0))  # unsigned: no
        bi = bi if bi < last else last  # negative-index wraparound in the gather
        bi = bi & np.uint32(0x7FFFFFFF)  # known < 2^31: 32-bit gather offsets
        old = seg[k]
        v = old + (k0 + kr * r + kp * aphi)
        v = lo if v < lo else v
        v = hi if v > hi else v
        free = r <= rb[bi]
        seg[k] = v if free else old
        cnt = np.int32(cnt + (np.int32(1) if free else np.int32(0)))
    return int(cnt)


@njit(cache=True, error_model="numpy")
def _free_run_sh(
    row: np.ndarray, c0: int, c1: int, x0: float, res: float, ax: float, dy: float,
    ct: float, st: float, beta: float, z_max: float, l_free: float, l0: float,
    lmin: float, lmax: float, rb: np.ndarray, small: bool,
) -> int:  # fmt: skip
    """As :func:`_free_run_small` (``small``) or :func:`_free_run`, with the shadow limit
    of :func:`_free_run_f32_sh` (phi in float64). Returns the cells updated."""
    a = -0.5 * l_free
    ib = 1.0 / beta
    iz = 1.0 / z_max
    nb = rb.shape[0]
    kb = nb / (2.0 * beta)
    seg = row[c0 : c1 + 1]
    cnt = 0
    for k in range(seg.shape[0]):
        dx = x0 + (c0 + k + 0.5) * res - ax
        r = math.sqrt(dx * dx + dy * dy)
        u = dx * ct + dy * st
        w = dy * ct - dx * st
        q = (w if w >= 0.0 else -w) / u
        aphi = _atan_small(q) if small else _atan_pos(q)
        phi = aphi if w >= 0.0 else -aphi
        bi = int((phi + beta) * kb)
        bi = 0 if bi < 0 else (nb - 1 if bi > nb - 1 else bi)
        old = seg[k]
        x = float(old) + a * ((z_max - r) * iz + (beta - aphi) * ib) - l0
        x = lmin if x < lmin else x
        x = lmax if x > lmax else x
        free = r <= rb[bi]
        seg[k] = np.float32(x) if free else old
        cnt += 1 if free else 0
    return cnt


@njit(cache=True, error_model="numpy")
def _free_shadowed(
    row: np.ndarray, c0: int, c1: int, x0: float, res: float, ax: float, dy: float,
    ct: float, st: float, beta: float, tanb: float, z_max: float, l_free: float,
    l0: float, lmin: float, lmax: float, rb: np.ndarray, lim_min: float, lim_max: float,
) -> int:  # fmt: skip
    """The free run row[c0:c1+1] with shadowing (limits ``rb``, their minimum and
    maximum); returns the cells updated. If the farthest cell of the run (r is convex
    along a row: an end) is within every limit, the plain vectorised loop; if the nearest
    is beyond every limit, nothing; otherwise the per-cell loop (one gather per cell).
    Bins are ~1 cell wide at the cone's reach (``nk``), so splitting a run by bins would
    cost as much as testing each cell; the per-cell loop is vectorised."""
    dxa = _dx(c0, x0, res, ax)
    dxb = _dx(c1, x0, res, ax)
    ra, rb_ = _r(dxa, dy), _r(dxb, dy)
    if max(ra, rb_) * (1.0 + 1e-6) <= lim_min:
        _free_plain(row, c0, c1, x0, res, ax, dy, ct, st, beta, tanb, z_max, l_free, l0,
                    lmin, lmax)  # fmt: skip
        return c1 - c0 + 1
    r_lo = abs(dy) if dxa <= 0.0 <= dxb else min(ra, rb_)
    if r_lo * (1.0 - 1e-6) > lim_max:
        return 0
    if tanb <= _TAN_PI_8:
        a = -0.5 * l_free
        return _free_run_f32_sh(
            row, c0, c1, np.float32(dxa), np.float32(res), np.float32(dy), np.float32(ct),
            np.float32(st), np.float32(2.0 * a - l0), np.float32(-a / z_max),
            np.float32(-a / beta), np.float32(lmin), np.float32(lmax), np.float32(beta),
            np.float32(rb.shape[0] / (2.0 * beta)), rb,
        )  # fmt: skip
    return _free_run_sh(row, c0, c1, x0, res, ax, dy, ct, st, beta, z_max, l_free, l0,
                        lmin, lmax, rb, tanb <= 0.66)  # fmt: skip


@intrinsic
def _i32_as_f32(typingctx, x):  # type: ignore[no-untyped-def, unused-ignore]
    """The float32 whose bits are the int32 ``x`` (an LLVM ``bitcast``; vectorises)."""
    if x != types.int32:
        return None

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def, unused-ignore]
        return builder.bitcast(args[0], ir.FloatType())

    return types.float32(types.int32), codegen


@njit(cache=True, fastmath=_FAST32, error_model="numpy")
def _gauss_f32(q: np.float32, k2: np.float32) -> np.float32:
    """``exp(-k2 atan(q)^2)`` for ``q >= 0`` in float32, branch-free so that it
    vectorises (called from a loop; LLVM inlines it): Cephes ``atanf`` with its range
    reduction (relative error ~2e-7) and Cephes ``expf`` (~1e-7; its argument clamped at
    -87, so that ``2^n`` stays a normal float32: below that the result is ~1e-38, which
    nothing added to it can tell from 0). The occupied increment of a cell is ``l_occ``
    times this, with ``q = |v| / u`` in the beam frame and ``k2 = 1 / (2 sigma^2)``."""
    big = q > np.float32(_T3P8)
    mid = q > np.float32(_TAN_PI_8)
    one = np.float32(1.0)
    # every lane's value finite (``ninf``): the reciprocal of q only where q is large
    qb = q if big else one
    xr = -one / qb if big else ((q - one) / (q + one) if mid else q)
    y0 = np.float32(math.pi / 2) if big else (np.float32(math.pi / 4) if mid else np.float32(0.0))
    z = xr * xr
    a = y0 + (xr + (xr * z) * (_F3 + z * (_F2 + z * (_F1 + z * _F0))))
    x = -(a * a) * k2
    x = x if x > np.float32(-87.0) else np.float32(-87.0)
    n = np.float32(math.floor(x * np.float32(_LOG2E) + np.float32(0.5)))
    g = (x - n * np.float32(0.693359375)) - n * np.float32(-2.12194440e-4)
    p = _G0 * g + _G1
    p = (((p * g + _G2) * g + _G3) * g + _G4) * g + _G5
    e = (p * (g * g) + g) + np.float32(1.0)
    bits = np.int32((np.int32(n) + np.int32(127)) << np.int32(23))
    return e * _i32_as_f32(bits)  # type: ignore[call-arg]


@njit(cache=True, error_model="numpy")
def _band_run(
    row: np.ndarray, c0: int, c1: int, x0: float, res: float, ax: float, dy: float,
    ct: float, st: float, zk: float, zp: float, h: float, tanb: float, k2: np.float32,
    l_occ: float, l0: float, lmin: float, lmax: float, evidence: bool,
) -> int:  # fmt: skip
    """The cells of occupied band k among row[c0:c1+1]: ``|r - z_k| < h``, ``r > 0``,
    ``u > 0`` and ``|v| <= u tan(beta)`` in the beam frame (the free pass's wedge test,
    :func:`_is_free`; the reference's ``|phi| <= beta`` up to rounding: a cell exactly on
    the wedge's edge may differ), and not in the previous band (``|r - z_p| < h``; ``zp =
    inf`` for the first: the ranges are ascending, which :func:`apply_cones` requires, so
    a cell of band k that lies in an earlier band lies in band k-1). Which cells in
    float64; their increment ``l_occ exp(-phi^2 / (2 sigma^2))`` from :func:`_gauss_f32`
    (float32, ~1e-7 relative), the sum in float64. Branch-free: LLVM vectorises the run.
    ``evidence``: the bare increment, no ``l0`` nor clamping. Returns the cells updated."""
    _simd_hints()  # type: ignore[call-arg]
    seg = row[c0 : c1 + 1]
    cnt = 0
    dyst = dy * st
    dyct = dy * ct
    for k in range(seg.shape[0]):
        dx = _dx(c0 + k, x0, res, ax)
        r = _r(dx, dy)
        u = dx * ct + dyst
        w = dyct - dx * st
        aw = w if w >= 0.0 else -w
        inside = (
            (abs(r - zk) < h) & (r != 0.0) & (u > 0.0) & (aw <= u * tanb)
            & (not abs(r - zp) < h)
        )  # fmt: skip
        # q finite in every lane (the float32 loop assumes no inf): u <= 0 is outside
        q = np.float32(aw) / np.float32(u if u > 1e-30 else 1e-30)
        inc = l_occ * np.float64(_gauss_f32(q, k2))
        old = np.float64(seg[k])
        new = old + inc if evidence else min(max(old + inc - l0, lmin), lmax)
        seg[k] = np.float32(new) if inside else seg[k]
        cnt += 1 if inside else 0
    return cnt


@njit(cache=True, error_model="numpy")
def _occ_row(
    row: np.ndarray, iy: int, dy: float, nx: int, x0: float, res: float, ax: float,
    ct: float, st: float, u1x: float, u1y: float, u2x: float, u2y: float,
    ez: np.ndarray, brows: np.ndarray, c: int, tanb: float, h: float, k2: np.float32,
    l_occ: float, l0: float, lmin: float, lmax: float, evidence: bool,
) -> int:  # fmt: skip
    """Occupied bands ``|r - z_k| < alpha / 2`` of one cone on one row (a few cells):
    band k only on its rows ``brows[c, k]``, on the (one or two) column runs where the
    band's annulus meets the wedge, each by :func:`_band_run` (cells with ``u <= 0`` are
    outside any cone with beta < pi/2). ``evidence``: add the bare increment (no ``l0``,
    no clamping), for the shadow evidence grid. ``tanb = tan(beta)``, ``k2 = 1 / (2
    sigma^2)``."""
    kmax = ez.shape[1]
    n_row = 0
    zp = np.inf
    for k in range(kmax):
        zk = ez[c, k]
        if not zk < np.inf:
            break
        if k > 0:
            zp = ez[c, k - 1]
        if iy < brows[c, k, 0] or iy > brows[c, k, 1]:
            continue
        lo, hi = _span(dy, zk + h, u1x, u1y, u2x, u2y)
        if hi < lo:
            continue
        ri = zk - h
        hin = math.sqrt(ri * ri - dy * dy) if ri > abs(dy) else 0.0
        for side in range(2):
            if side == 0:
                a, b = lo, min(hi, -hin)
            else:
                a, b = max(lo, hin), hi
            if hin == 0.0 and side == 1:
                break
            if hin == 0.0:
                b = hi
            if b < a:
                continue
            c0 = max(0, int(math.ceil((ax + a - x0) / res - 0.5)) - 1)
            c1 = min(nx - 1, int(math.floor((ax + b - x0) / res - 0.5)) + 1)
            if c1 >= c0:
                n_row += _band_run(row, c0, c1, x0, res, ax, dy, ct, st, zk, zp, h, tanb,
                                   k2, l_occ, l0, lmin, lmax, evidence)  # fmt: skip
    return n_row


@njit(cache=True, inline="always", error_model="numpy")
def _sector_rows(
    ay: float,
    th: float,
    beta: float,
    r_in: float,
    r_out: float,
    y0: float,
    res: float,
    ny: int,
) -> tuple[int, int]:
    """Rows (with one guard row each side) whose centres can hold cells of the annular
    sector ``r_in <= r <= r_out``, ``|phi| <= beta`` around the apex; (1, 0) if none. y
    is linear in r along a ray, and on an arc extreme at its ends or at phi = +-pi/2."""
    if not r_out > 0.0:
        return 1, 0
    lo, hi = ay, ay
    if r_in > 0.0:
        lo, hi = np.inf, -np.inf
    for r in (r_in, r_out):
        for a in (th - beta, th + beta):
            y = ay + r * math.sin(a)
            lo, hi = min(lo, y), max(hi, y)
        if abs(_wrap(0.5 * math.pi - th)) <= beta:
            hi = max(hi, ay + r)
            lo = min(lo, ay + r)
        if abs(_wrap(-0.5 * math.pi - th)) <= beta:
            lo = min(lo, ay - r)
            hi = max(hi, ay - r)
    r0 = max(0, int(math.ceil((lo - y0) / res - 0.5)) - 1)
    r1 = min(ny - 1, int(math.floor((hi - y0) / res - 0.5)) + 1)
    return r0, r1


@njit(cache=True, error_model="numpy")
def _band_rows(
    cy: np.ndarray, ctheta: np.ndarray, ez: np.ndarray, beta: float, h: float, y0: float,
    res: float, ny: int,
) -> np.ndarray:  # fmt: skip
    """(n, K, 2) rows of each cone's occupied band k (``ez[c, k] +- h``)."""
    n, kmax = ez.shape
    out = np.empty((n, kmax, 2), dtype=np.int64)
    for c in range(n):
        for k in range(kmax):
            z = ez[c, k]
            if z < np.inf:
                out[c, k, 0], out[c, k, 1] = _sector_rows(
                    cy[c], ctheta[c], beta, max(0.0, z - h), z + h, y0, res, ny
                )
            else:
                out[c, k, 0], out[c, k, 1] = 1, 0
    return out


@njit(cache=True, error_model="numpy")
def _with_bands(r0: int, r1: int, bands: np.ndarray) -> tuple[int, int]:
    """The smallest row span holding rows ``r0..r1`` (empty when ``r1 < r0``) and every
    non-empty band span ``bands[k] = (first, last)`` of one cone (:func:`_band_rows`)."""
    for k in range(bands.shape[0]):
        if bands[k, 1] >= bands[k, 0]:
            if r1 < r0:
                r0, r1 = bands[k, 0], bands[k, 1]
            else:
                r0 = min(r0, bands[k, 0])
                r1 = max(r1, bands[k, 1])
    return r0, r1


@njit(cache=True, error_model="numpy")
def _row_stride(n: int) -> int:
    """A stride coprime to n: ``(i * stride) % n`` visits 0..n-1 in a scattered order,
    which balances the static chunks of ``prange`` across threads."""
    for cand in (7919, 7907, 7901, 7883, 7879):
        if math.gcd(cand, n) == 1:
            return cand
    return 1


@njit(cache=True, error_model="numpy")
def _row(
    row: np.ndarray,
    iy: int,
    dy: float,
    nx: int,
    x0: float,
    res: float,
    ax: float,
    th: float,
    ct: float,
    st: float,
    u1x: float,
    u1y: float,
    u2x: float,
    u2y: float,
    ez: np.ndarray,
    brows: np.ndarray,
    c: int,
    free_row: bool,
    band_row: bool,
    r_free: float,
    beta: float,
    tanb: float,
    z_max: float,
    h: float,
    inv2s2: float,
    l_occ: float,
    l_free: float,
    l0: float,
    lmin: float,
    lmax: float,
    shadow: bool,
    lim_c: np.ndarray,
    nb: int,
    lim_min: float,
) -> int:
    """Apply one cone to one grid row; return the cells updated.

    ``shadow``: a free cell is updated only if ``r <= limit[bin]`` (the cone's shadow
    limits ``lim_c[:nb]``, ``nb`` bins across ``[-beta, beta]``, finite, ``lim_min`` their
    minimum); ``r_free`` is then at most the largest limit."""
    n_row = 0
    # pass 1: free cells (one contiguous run per row: wedge and disc are convex)
    if free_row:
        lo, hi = _span(dy, r_free, u1x, u1y, u2x, u2y)
        if hi >= lo:
            c0 = max(0, int(math.ceil((ax + lo - x0) / res - 0.5)) - 1)
            c1 = min(nx - 1, int(math.floor((ax + hi - x0) / res - 0.5)) + 1)
            while c0 <= c1 and not _is_free(c0, x0, res, ax, dy, ct, st, tanb, r_free):
                c0 += 1
            while c1 >= c0 and not _is_free(c1, x0, res, ax, dy, ct, st, tanb, r_free):
                c1 -= 1
            if c1 >= c0:
                if shadow:
                    n_row += _free_shadowed(row, c0, c1, x0, res, ax, dy, ct, st, beta,
                                            tanb, z_max, l_free, l0, lmin, lmax,
                                            lim_c[:nb], lim_min, r_free)  # fmt: skip
                else:
                    _free_plain(row, c0, c1, x0, res, ax, dy, ct, st, beta, tanb, z_max,
                                l_free, l0, lmin, lmax)  # fmt: skip
                    n_row += c1 - c0 + 1
    # pass 2: occupied bands
    if not band_row:
        return n_row
    n_row += _occ_row(row, iy, dy, nx, x0, res, ax, ct, st, u1x, u1y, u2x, u2y, ez, brows, c,
                      tanb, h, np.float32(inv2s2), l_occ, l0, lmin, lmax, False)  # fmt: skip
    return n_row


@njit(cache=True, parallel=True, error_model="numpy")
def apply_cones(
    grid: np.ndarray,
    x0: float,
    y0: float,
    res: float,
    cx: np.ndarray,
    cy: np.ndarray,
    ctheta: np.ndarray,
    ez: np.ndarray,
    beta: float,
    z_max: float,
    alpha: float,
    sigma: float,
    l_occ: float,
    l_free: float,
    l0: float,
    lmin: float,
    lmax: float,
    r_noecho: float,
    shadow: bool,
    tab: np.ndarray,
    nk: np.ndarray,
) -> int:
    """Apply cones to a (ny, nx) float32 log-odds grid in place; return cell updates.

    ``ez`` is (n_cones, K) float64: each cone's echo ranges, ascending, padded with
    ``inf``; ranges >= z_max must already be replaced by ``inf``. The free pass tests the
    bands of the two nearest echoes only; farther bands cannot reach the free region when
    echoes of one direction are more than alpha apart, which extraction guarantees
    (``min_separation``); the occupied pass handles any K. A cone without echoes is
    free up to ``r_noecho`` (<= z_max).

    ``shadow``: reflector shadowing; ``tab`` and ``nk`` are the shadow limits of
    :func:`shadow_limits` (``nk[c]`` ray bins), and a free cell of cone c is updated only
    if ``r <= tab[c, bin]``. Without shadowing pass ``tab`` of shape (n_cones, 1) and any
    ``nk``.
    """
    ny, nx = grid.shape
    h = 0.5 * alpha
    tanb = math.tan(beta)
    inv2s2 = 1.0 / (2.0 * sigma * sigma)
    kmax = ez.shape[1]
    n = cx.shape[0]
    # per-cone constants: cos/sin of the axis and of both wedge edges, radii, row ranges
    geo = np.empty((n, 10))
    rows = np.empty((n, 6), dtype=np.int64)  # all rows, free-sector rows, band rows
    brows = _band_rows(cy, ctheta, ez, beta, h, y0, res, ny)
    # the limits for the float32 loops (compiled assuming finite values): inf -> f32 max,
    # the same decisions since every r is smaller
    lims = np.empty((n, tab.shape[1]), dtype=np.float32)
    lo_hi = np.empty((n, 2))  # smallest and largest limit of each cone
    for c in range(n):
        lo_hi[c, 0], lo_hi[c, 1] = np.inf, -np.inf
        for k in range(tab.shape[1]):
            lims[c, k] = min(tab[c, k], _F32_MAX)
            if k < nk[c]:
                lo_hi[c, 0] = min(lo_hi[c, 0], tab[c, k])
                lo_hi[c, 1] = max(lo_hi[c, 1], tab[c, k])
    for c in range(n):
        ay, th = cy[c], ctheta[c]
        z1 = ez[c, 0] if kmax > 0 else np.inf
        geo[c, 0], geo[c, 1] = math.cos(th), math.sin(th)
        geo[c, 2], geo[c, 3] = math.cos(th - beta), math.sin(th - beta)
        geo[c, 4], geo[c, 5] = math.cos(th + beta), math.sin(th + beta)
        geo[c, 6] = z1
        geo[c, 7] = ez[c, 1] if kmax > 1 else np.inf
        geo[c, 8] = z1 - h if z1 < np.inf else r_noecho  # free pass: 0 < r <= this
        geo[c, 9] = np.inf
        if shadow:
            geo[c, 8] = min(geo[c, 8], lo_hi[c, 1])
            geo[c, 9] = lo_hi[c, 0]
        rows[c, 2], rows[c, 3] = _sector_rows(ay, th, beta, 0.0, geo[c, 8], y0, res, ny)
        rows[c, 0], rows[c, 1] = _with_bands(rows[c, 2], rows[c, 3], brows[c])
        rows[c, 4], rows[c, 5] = _with_bands(1, 0, brows[c])
    # One parallel region over rows; each row applies every cone in order, so each cell
    # sees its updates in cone order whatever the thread count (bit-identical results).
    # Rows are visited in a scattered order (stride coprime to ny) to balance the static
    # chunks of prange across threads.
    stride = _row_stride(ny)
    counts = np.zeros(ny, dtype=np.int64)
    for i in prange(ny):
        iy = (i * stride) % ny
        yc = y0 + (iy + 0.5) * res
        row = grid[iy]
        acc = 0
        for c in range(n):
            if iy < rows[c, 0] or iy > rows[c, 1]:
                continue
            free_row = iy >= rows[c, 2] and iy <= rows[c, 3]
            band_row = iy >= rows[c, 4] and iy <= rows[c, 5]
            acc += _row(
                row, iy, yc - cy[c], nx, x0, res, cx[c], ctheta[c], geo[c, 0], geo[c, 1],
                geo[c, 2], geo[c, 3], geo[c, 4], geo[c, 5], ez, brows, c,
                free_row, band_row, geo[c, 8], beta, tanb, z_max, h, inv2s2,
                l_occ, l_free, l0, lmin, lmax, shadow, lims[c], nk[c], geo[c, 9],
            )  # fmt: skip
        counts[iy] = acc
    return counts.sum()


@njit(cache=True, parallel=True, error_model="numpy")
def occupied_evidence(
    ev: np.ndarray, x0: float, y0: float, res: float, cx: np.ndarray, cy: np.ndarray,
    ctheta: np.ndarray, ez: np.ndarray, beta: float, z_max: float, alpha: float,
    sigma: float, l_occ: float,
) -> None:  # fmt: skip
    """Shadow pass 1: add every cone's occupied increments (the bands of
    :func:`apply_cones`, same formula) to the float32 grid ``ev`` in place, without
    ``l0`` and without clamping. Rows in parallel, cones in order: bit-identical for any
    thread count (and the sum does not depend on the order of measurements beyond float32
    rounding, which is fixed by the cone order)."""
    ny, nx = ev.shape
    h = 0.5 * alpha
    tanb = math.tan(beta)
    k2 = np.float32(1.0 / (2.0 * sigma * sigma))
    n = cx.shape[0]
    geo = np.empty((n, 6))
    rows = np.empty((n, 2), dtype=np.int64)
    brows = _band_rows(cy, ctheta, ez, beta, h, y0, res, ny)
    for c in range(n):
        th = ctheta[c]
        geo[c, 0], geo[c, 1] = math.cos(th - beta), math.sin(th - beta)
        geo[c, 2], geo[c, 3] = math.cos(th + beta), math.sin(th + beta)
        geo[c, 4], geo[c, 5] = math.cos(th), math.sin(th)
        rows[c, 0], rows[c, 1] = _with_bands(1, 0, brows[c])
    stride = _row_stride(ny)
    for i in prange(ny):
        iy = (i * stride) % ny
        yc = y0 + (iy + 0.5) * res
        row = ev[iy]
        for c in range(n):
            if iy < rows[c, 0] or iy > rows[c, 1]:
                continue
            _occ_row(row, iy, yc - cy[c], nx, x0, res, cx[c], geo[c, 4], geo[c, 5],
                     geo[c, 0], geo[c, 1], geo[c, 2], geo[c, 3], ez, brows, c, tanb, h,
                     k2, l_occ, 0.0, 0.0, 0.0, True)  # fmt: skip
