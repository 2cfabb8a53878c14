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

One free loop, six compiled variants
------------------------------------
The free loop is written once, in :func:`_free_loop`, a factory that compiles it for
three choices made when the module is imported: ``single`` (float32 arithmetic and
fastmath flags, or float64 without), ``reduced_atan`` (float64 only: Cephes ``atan``
with its range reduction for ``tan(beta) > 0.66``, or the polynomial alone) and
``shadowed`` (a cell is updated only within the shadow limit of its ray bin). The
choices are closure constants: numba prunes the branches they decide before typing, so
each variant is compiled as if written out alone (the pruned branches may even use
other types), and the loop of each variant does the float operations of the five loops
it replaces, in the same order. A factory rather than ``numba.literally`` or
``overload``: the fastmath flags, which decide the float32 results (contraction, the
reciprocal estimate), belong to a dispatcher, so each precision needs its own; closure
constants are also part of numba's cache key, so every variant is cached.

Data
----
The cones come in as :class:`ConeArrays` and the model as :class:`InverseModel`
(NamedTuples, which numba passes as flat scalars); inside, each cone's constants are one
:data:`CONE` record and each row's geometry as seen from a cone one :class:`_RowFrame`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.extending import intrinsic

__all__ = [
    "CONE",
    "ConeArrays",
    "GridFrame",
    "InverseModel",
    "apply_cones",
    "occupied_evidence",
]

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


#: tan(beta) up to which the float64 free loop needs no range reduction of ``atan``.
_TAN_SMALL = 0.66


class GridFrame(NamedTuple):
    """Where a grid lies: the world position of its lower-left corner and its cell side."""

    x0: float  #: m
    y0: float  #: m
    res: float  #: m, cell side


class ConeArrays(NamedTuple):
    """The cones as the kernels take them, one entry per cone, float64, C-contiguous."""

    x: np.ndarray  #: (n,) m, apex
    y: np.ndarray  #: (n,) m, apex
    theta: np.ndarray  #: (n,) rad, beam world direction
    ranges: np.ndarray  #: (n, K) m, echo ranges ascending, ``inf`` padding (and >= z_max)
    r_free: np.ndarray  #: (n,) m, free radius: the free pass covers ``0 < r <= r_free``


class InverseModel(NamedTuple):
    """The inverse sensor model's parameters (:func:`ogm.sensor_model.inverse_sensor_model`)
    and the clamping bounds."""

    beta: float  #: rad, half-angle of the cone, < pi/2
    z_max: float  #: m, reach of the free increment
    alpha: float  #: m, width of an occupied band
    sigma: float  #: rad, angular width of the occupied Gaussian
    l_occ: float  #: log-odds, occupied increment on the axis
    l_free: float  #: log-odds, free increment scale
    l0: float  #: log-odds, prior
    lmin: float  #: log-odds, clamping bound
    lmax: float  #: log-odds, clamping bound


class _Model(NamedTuple):
    """:class:`InverseModel` with the constants the loops derive from it."""

    beta: float  #: rad
    tanb: float  #: tan(beta)
    z_max: float  #: m
    h: float  #: m, half band width alpha / 2
    k2: np.float32  #: 1 / (2 sigma^2), rad^-2
    l_occ: float
    l_free: float
    l0: float
    lmin: float
    lmax: float


class _Grid(NamedTuple):
    """A grid's frame and shape."""

    x0: float  #: m
    y0: float  #: m
    res: float  #: m
    nx: int  #: columns
    ny: int  #: rows


class _RowFrame(NamedTuple):
    """One grid row seen from a cone's apex: the centre of column ``ix`` lies at
    ``(x0 + (ix + 1/2) res - ax, dy)`` from the apex; ``(ct, st)`` is the beam axis."""

    x0: float  #: m, grid origin
    res: float  #: m, cell side
    ax: float  #: m, apex x
    dy: float  #: m, row centre y less apex y
    ct: float  #: cos(theta)
    st: float  #: sin(theta)


#: Per-cone constants of the kernels, one record per cone (float64 unless said):
#:
#: - ``ax``, ``ay`` (m): the apex;
#: - ``ct``, ``st``: cos and sin of the beam direction theta;
#: - ``right_x``, ``right_y``: unit vector of the wedge's right edge, at ``theta - beta``;
#: - ``left_x``, ``left_y``: of its left edge, at ``theta + beta``;
#: - ``r_free`` (m): the free pass covers ``0 < r <= r_free`` (with shadowing at most the
#:   largest shadow limit);
#: - ``lim_min`` (m): the smallest shadow limit (``inf`` without shadowing);
#: - ``n_bins`` (int64): the cone's shadow ray bins;
#: - ``row_lo``, ``row_hi`` (int64): the rows the cone touches at all; ``free_lo``,
#:   ``free_hi`` those of its free sector; ``band_lo``, ``band_hi`` those of its bands
#:   (empty spans as ``lo > hi``).
CONE = np.dtype(
    [(f, np.float64) for f in ("ax", "ay", "ct", "st", "right_x", "right_y", "left_x",
                                "left_y", "r_free", "lim_min")]
    + [(f, np.int64) for f in ("n_bins", "row_lo", "row_hi", "free_lo", "free_hi",
                                "band_lo", "band_hi")],
    align=True,
)  # fmt: skip


class _Single(NamedTuple):
    """Constants of one float32 free run (every field float32): cell k lies at
    ``(dx0 + k res, dy)`` from the apex; its value becomes ``l + k0 + kr r + kp |phi|``
    clamped to ``[lo, hi]`` (the free increment expanded, see :func:`_single_run`); its
    ray bin is ``(phi + b) kb``."""

    dx0: np.float32
    res: np.float32
    dy: np.float32
    ct: np.float32
    st: np.float32
    k0: np.float32
    kr: np.float32
    kp: np.float32
    lo: np.float32
    hi: np.float32
    b: np.float32
    kb: np.float32


class _Double(NamedTuple):
    """Constants of one float64 free run: cell ``c0 + k`` lies at ``(x0 + (c0 + k + 1/2)
    res - ax, dy)`` from the apex; its value becomes ``l + a ((z_max - r) iz + (beta -
    |phi|) ib) - l0`` clamped to ``[lo, hi]``, ``a = -l_free / 2``, ``iz = 1 / z_max``,
    ``ib = 1 / beta``; its ray bin is ``(phi + beta) kb``."""

    x0: float
    res: float
    ax: float
    dy: float
    ct: float
    st: float
    a: float
    iz: float
    ib: float
    z_max: float
    beta: float
    l0: float
    lo: float
    hi: float
    kb: float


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
def _atan_small(x: float) -> float:
    """Cephes ``atan`` for 0 <= x <= 0.66 (no range reduction), double precision."""
    z = x * x
    p = (((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4
    q = ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4
    return x * (z * p / q) + x


@njit(cache=True, inline="always", error_model="numpy")
def _atanf_small(x: np.float32) -> np.float32:
    """Cephes ``atanf`` for 0 <= x <= tan(pi/8) (no range reduction), float32."""
    z = x * x
    return x + (x * z) * (_F3 + z * (_F2 + z * (_F1 + z * _F0)))


@njit(cache=True, inline="always", error_model="numpy")
def _wrap_angle(a: float) -> float:
    """The compiled twin of :func:`gwcore.frames.wrap_angle`: ``a`` wrapped to (-pi, pi],
    rad, exactly (``fmod`` is exact and each correction subtracts numbers within a factor
    of two of each other), the same float64 as the NumPy function for every ``a``."""
    r = np.fmod(a, 2.0 * math.pi)
    r = r - 2.0 * math.pi if r > math.pi else r
    return r + 2.0 * math.pi if r <= -math.pi else r


@njit(cache=True, inline="always", error_model="numpy")
def _span(dy: float, radius: float, cone: Any) -> tuple[float, float]:
    """x-interval (relative to the apex) of the cone's wedge and the disc ``r <= radius``
    on a line at height dy above the apex; (1, -1) if empty."""
    if abs(dy) > radius:
        return 1.0, -1.0
    h = math.sqrt(radius * radius - dy * dy)
    lo, hi = -h, h
    u1x, u1y = cone.right_x, cone.right_y
    u2x, u2y = cone.left_x, cone.left_y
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
def _columns(a: float, b: float, f: _RowFrame, nx: int) -> tuple[int, int]:
    """The columns (with one guard column each side, clipped to the grid) whose centres
    can lie in ``[a, b]`` (x relative to the apex)."""
    c0 = max(0, int(math.ceil((f.ax + a - f.x0) / f.res - 0.5)) - 1)
    c1 = min(nx - 1, int(math.floor((f.ax + b - f.x0) / f.res - 0.5)) + 1)
    return c0, c1


@njit(cache=True, inline="always", error_model="numpy")
def _dx(ix: int, f: _RowFrame) -> float:
    """x of the centre of column ix relative to the apex (the one formula for it)."""
    return f.x0 + (ix + 0.5) * f.res - f.ax


@njit(cache=True, inline="always", error_model="numpy")
def _r(dx: float, dy: float) -> float:
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True, inline="always", error_model="numpy")
def _is_free(ix: int, f: _RowFrame, tanb: float, r_free: float) -> bool:
    """Exact free-pass test of one cell: inside the wedge, 0 < r <= r_free."""
    dx = _dx(ix, f)
    dy = f.dy
    r = math.sqrt(dx * dx + dy * dy)
    u = dx * f.ct + dy * f.st
    v = abs(dy * f.ct - dx * f.st)
    return u > 0.0 and v <= u * tanb and r <= r_free


@njit(cache=True, inline="always", error_model="numpy")
def _bin_single(phi: np.float32, run: _Single, last: np.uint32) -> np.uint32:
    """Ray bin of angle phi in a float32 run, clipped to ``0..last``. Every lane 32 bits
    wide, so that LLVM gathers 16 limits a 512-bit vector: unsigned (no negative-index
    wraparound), and masked to below 2^31 (a no-op) for 32-bit gather offsets."""
    t = (phi + run.b) * run.kb
    bi = np.uint32(t if t > np.float32(0.0) else np.float32(0.0))
    bi = bi if bi < last else last
    return bi & np.uint32(0x7FFFFFFF)


@njit(cache=True, inline="always", error_model="numpy")
def _bin_double(phi: float, run: _Double, n_bins: int) -> int:
    """Ray bin of angle phi in a float64 run, clipped to ``0..n_bins - 1``."""
    bi = int((phi + run.beta) * run.kb)
    return 0 if bi < 0 else (n_bins - 1 if bi > n_bins - 1 else bi)


def _free_loop(single: bool, reduced_atan: bool, shadowed: bool) -> Callable[..., int]:
    """The free loop, compiled for one variant (see the module's docstring).

    The loop adds the free increment to ``row[c0:c1+1]``, every cell known free (decided
    in float64 before), and returns the cells updated. ``run``: a :class:`_Single`
    (``single``) or :class:`_Double`. ``single``: float32 (for tan(beta) <= tan(pi/8),
    Cephes ``atanf``, relative error ~2e-7) with :data:`_FAST32` and the hints of
    :func:`_simd_hints`; else float64, Cephes ``atan`` with its range reduction
    (``reduced_atan``, any beta < pi/2) or without (tan(beta) <= 0.66). ``shadowed``: a
    cell is updated only if ``r <= limits[bin]``, the shadow limit of the ray bin of its
    angle phi (``limits.size`` bins of equal width across ``[-beta, beta]``; phi from
    the same ``atan``), branch-free (a select and a gather); ``limits`` finite
    (:data:`_F32_MAX` for unblocked bins). Without ``shadowed`` ``limits`` is not read.

    In the float32 shadowed variant every lane is 32 bits wide (the counter, the bin
    index, :func:`_bin_single`), so that LLVM runs 16 cells a 512-bit vector with a dword
    gather (numba adds two int32 in int64, hence the explicit ``I(cnt + ...)``); its
    division is then rounded like the plain variant's (``vrcp14ps``), so free cells are
    computed alike with and without shadowing.
    """
    F = np.float32 if single else np.float64
    I = np.int32 if single else np.int64  # noqa: E741

    @njit(cache=True, fastmath=_FAST32 if single else False, error_model="numpy")
    def free_loop(row: np.ndarray, c0: int, c1: int, run: Any, limits: np.ndarray) -> int:
        if single:
            _simd_hints()  # type: ignore[call-arg]
        zero = F(0.0)
        if shadowed:
            if single:
                last = np.uint32(limits.shape[0] - 1)
            else:
                n_bins = limits.shape[0]
        # the squares here, not in the caller: LLVM then knows dx^2 + dy^2 >= 0 and uses
        # the sqrt instruction instead of a call of ``sqrtf``
        dy2 = run.dy * run.dy
        dyct = run.dy * run.ct
        dyst = run.dy * run.st
        seg = row[c0 : c1 + 1]  # 0-based view: no wraparound test, so LLVM vectorises
        cnt = I(0)
        for k in range(I(seg.shape[0])):  # int32 if single: one conversion a vector
            if single:
                dx = run.dx0 + F(k) * run.res
            else:
                dx = run.x0 + (c0 + k + 0.5) * run.res - run.ax
            r = np.sqrt(dx * dx + dy2)
            u = dx * run.ct + dyst
            w = dyct - dx * run.st
            q = (w if w >= zero else -w) / u
            if single:
                aphi = _atanf_small(q)
            elif reduced_atan:
                aphi = _atan_pos(q)
            else:
                aphi = _atan_small(q)
            old = seg[k]
            if single:
                v = old + (run.k0 + run.kr * r + run.kp * aphi)
            else:
                inc = run.a * ((run.z_max - r) * run.iz + (run.beta - aphi) * run.ib)
                v = float(old) + inc - run.l0
            v = run.lo if v < run.lo else v
            v = run.hi if v > run.hi else v
            if shadowed:
                phi = aphi if w >= zero else -aphi
                if single:
                    free = r <= limits[_bin_single(phi, run, last)]
                else:
                    free = r <= limits[_bin_double(phi, run, n_bins)]
                seg[k] = np.float32(v) if free else old
                cnt = I(cnt + (I(1) if free else I(0)))
            else:
                seg[k] = np.float32(v)
        if shadowed:
            return int(cnt)
        return int(seg.shape[0])

    return free_loop


_FREE_SINGLE = _free_loop(single=True, reduced_atan=False, shadowed=False)
_FREE_SINGLE_SHADOWED = _free_loop(single=True, reduced_atan=False, shadowed=True)
_FREE_DOUBLE = _free_loop(single=False, reduced_atan=False, shadowed=False)
_FREE_DOUBLE_SHADOWED = _free_loop(single=False, reduced_atan=False, shadowed=True)
_FREE_REDUCED = _free_loop(single=False, reduced_atan=True, shadowed=False)
_FREE_REDUCED_SHADOWED = _free_loop(single=False, reduced_atan=True, shadowed=True)


@njit(cache=True, inline="always", error_model="numpy")
def _single_run(c0: int, f: _RowFrame, m: _Model, n_bins: int) -> _Single:
    """The float32 constants of a free run from column c0: the free increment
    ``a ((z_max - r) / z_max + (beta - |phi|) / beta) - l0``, ``a = -l_free / 2``,
    expanded to ``(2 a - l0) - (a / z_max) r - (a / beta) |phi|``."""
    a = -0.5 * m.l_free
    return _Single(
        np.float32(_dx(c0, f)), np.float32(f.res), np.float32(f.dy), np.float32(f.ct),
        np.float32(f.st),
        np.float32(2.0 * a - m.l0), np.float32(-a / m.z_max), np.float32(-a / m.beta),
        np.float32(m.lmin), np.float32(m.lmax), np.float32(m.beta),
        np.float32(n_bins / (2.0 * m.beta)),
    )  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def _double_run(f: _RowFrame, m: _Model, n_bins: int) -> _Double:
    """The float64 constants of a free run."""
    return _Double(
        f.x0, f.res, f.ax, f.dy, f.ct, f.st, -0.5 * m.l_free,
        1.0 / m.z_max, 1.0 / m.beta, m.z_max, m.beta, m.l0, m.lmin, m.lmax,
        n_bins / (2.0 * m.beta),
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def _free_cells(
    row: np.ndarray, c0: int, c1: int, f: _RowFrame, m: _Model, limits: np.ndarray,
    shadowed: bool,
) -> int:  # fmt: skip
    """The free increments on ``row[c0:c1+1]``, every cell known free, by the variant of
    the free loop for this beta; ``shadowed``: within ``limits`` only. Returns the cells
    updated."""
    if m.tanb <= _TAN_PI_8:
        single = _single_run(c0, f, m, limits.shape[0])
        if shadowed:
            return _FREE_SINGLE_SHADOWED(row, c0, c1, single, limits)
        return _FREE_SINGLE(row, c0, c1, single, limits)
    run = _double_run(f, m, limits.shape[0])
    if m.tanb <= _TAN_SMALL:
        if shadowed:
            return _FREE_DOUBLE_SHADOWED(row, c0, c1, run, limits)
        return _FREE_DOUBLE(row, c0, c1, run, limits)
    if shadowed:
        return _FREE_REDUCED_SHADOWED(row, c0, c1, run, limits)
    return _FREE_REDUCED(row, c0, c1, run, limits)


@njit(cache=True, error_model="numpy")
def _free_shadowed(
    row: np.ndarray, c0: int, c1: int, f: _RowFrame, m: _Model, limits: np.ndarray,
    lim_min: float, lim_max: float,
) -> int:  # fmt: skip
    """The free run row[c0:c1+1] with shadowing (``limits``, their minimum and maximum);
    returns the cells updated. If the farthest cell of the run (r is convex along a row:
    an end) is within every limit, the plain loop; if the nearest is beyond every limit,
    nothing; otherwise the shadowed loop (one gather per cell). Bins are ~1 cell wide at
    the cone's reach, so splitting a run by bins would cost as much as testing each cell;
    the shadowed loop is vectorised."""
    dxa, dxb = _dx(c0, f), _dx(c1, f)
    ra, rb = _r(dxa, f.dy), _r(dxb, f.dy)
    if max(ra, rb) * (1.0 + 1e-6) <= lim_min:
        return _free_cells(row, c0, c1, f, m, limits, False)
    r_lo = abs(f.dy) if dxa <= 0.0 <= dxb else min(ra, rb)
    if r_lo * (1.0 - 1e-6) > lim_max:
        return 0
    return _free_cells(row, c0, c1, f, m, limits, True)


@njit(cache=True, error_model="numpy")
def _free_pass(
    row: np.ndarray, f: _RowFrame, nx: int, cone: Any, m: _Model, limits: np.ndarray,
    shadowed: bool,
) -> int:  # fmt: skip
    """Pass 1 of one cone on one row: its free cells, one contiguous run (wedge and disc
    are convex), found from the span of :func:`_span` and trimmed by the exact test
    :func:`_is_free`. ``shadowed``: a cell is updated only within its shadow limit (the
    cone's ``limits``, finite); ``cone.r_free`` is then at most the largest limit."""
    r_free = cone.r_free
    lo, hi = _span(f.dy, r_free, cone)
    if hi < lo:
        return 0
    c0, c1 = _columns(lo, hi, f, nx)
    while c0 <= c1 and not _is_free(c0, f, m.tanb, r_free):
        c0 += 1
    while c1 >= c0 and not _is_free(c1, f, m.tanb, r_free):
        c1 -= 1
    if c1 < c0:
        return 0
    if shadowed:
        return _free_shadowed(row, c0, c1, f, m, limits, cone.lim_min, r_free)
    return _free_cells(row, c0, c1, f, m, limits, False)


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
    row: np.ndarray, c0: int, c1: int, f: _RowFrame, zk: float, zp: float, m: _Model,
    evidence: bool,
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
    dy, ct, st = f.dy, f.ct, f.st
    h, tanb, k2, l_occ = m.h, m.tanb, m.k2, m.l_occ
    l0, lmin, lmax = m.l0, m.lmin, m.lmax
    dyst = dy * st
    dyct = dy * ct
    for k in range(seg.shape[0]):
        dx = _dx(c0 + k, f)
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
    row: np.ndarray, iy: int, f: _RowFrame, nx: int, cone: Any, ranges: np.ndarray,
    bands: np.ndarray, m: _Model, evidence: bool,
) -> int:  # fmt: skip
    """Pass 2 of one cone on one row: its occupied bands ``|r - z_k| < alpha / 2`` (a few
    cells), band k (range ``ranges[k]``) only on its rows ``bands[k]``, on the (one or two)
    column runs where the band's annulus meets the wedge, each by :func:`_band_run` (cells
    with ``u <= 0`` are outside any cone with beta < pi/2). ``evidence``: add the bare
    increment (no ``l0``, no clamping), for the shadow evidence grid."""
    h, dy = m.h, f.dy
    n_row = 0
    zp = np.inf
    for k in range(ranges.shape[0]):
        zk = ranges[k]
        if not zk < np.inf:
            break
        if k > 0:
            zp = ranges[k - 1]
        if iy < bands[k, 0] or iy > bands[k, 1]:
            continue
        lo, hi = _span(dy, zk + h, cone)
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
            c0, c1 = _columns(a, b, f, nx)
            if c1 >= c0:
                n_row += _band_run(row, c0, c1, f, zk, zp, m, evidence)
    return n_row


@njit(cache=True, inline="always", error_model="numpy")
def _sector_rows(
    ay: float, th: float, beta: float, r_in: float, r_out: float, g: _Grid
) -> tuple[int, int]:
    """Rows (with one guard row each side) whose centres can hold cells of the annular
    sector ``r_in <= r <= r_out``, ``|phi| <= beta`` around the apex ``(., ay)`` of a cone
    along ``th``; (1, 0) if none. y is linear in r along a ray, and on an arc extreme at
    its ends or at phi = +-pi/2."""
    if not r_out > 0.0:
        return 1, 0
    lo, hi = ay, ay
    if r_in > 0.0:
        lo, hi = np.inf, -np.inf
    for r in (r_in, r_out):
        for a in (th - beta, th + beta):
            y = ay + r * math.sin(a)
            lo, hi = min(lo, y), max(hi, y)
        if abs(_wrap_angle(0.5 * math.pi - th)) <= beta:
            hi = max(hi, ay + r)
            lo = min(lo, ay + r)
        if abs(_wrap_angle(-0.5 * math.pi - th)) <= beta:
            lo = min(lo, ay - r)
            hi = max(hi, ay - r)
    r0 = max(0, int(math.ceil((lo - g.y0) / g.res - 0.5)) - 1)
    r1 = min(g.ny - 1, int(math.floor((hi - g.y0) / g.res - 0.5)) + 1)
    return r0, r1


@njit(cache=True, error_model="numpy")
def _band_rows(cones: ConeArrays, beta: float, h: float, g: _Grid) -> np.ndarray:
    """(n, K, 2) rows of each cone's occupied band k (``ranges[c, k] +- h``)."""
    ez = cones.ranges
    n, kmax = ez.shape
    out = np.empty((n, kmax, 2), dtype=np.int64)
    for c in range(n):
        for k in range(kmax):
            z = ez[c, k]
            if z < np.inf:
                out[c, k, 0], out[c, k, 1] = _sector_rows(
                    cones.y[c], cones.theta[c], beta, max(0.0, z - h), z + h, g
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
def _compiled_model(model: InverseModel, evidence: bool) -> _Model:
    """``model`` with its derived constants; ``evidence``: for the evidence grid, no
    ``l0`` and no clamping bounds (both 0, unused by the bare increment)."""
    l0, lmin, lmax = (0.0, 0.0, 0.0) if evidence else (model.l0, model.lmin, model.lmax)
    return _Model(
        model.beta, math.tan(model.beta), model.z_max, 0.5 * model.alpha,
        np.float32(1.0 / (2.0 * model.sigma * model.sigma)), model.l_occ, model.l_free,
        l0, lmin, lmax,
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def _cone_records(cones: ConeArrays, beta: float, bands: np.ndarray) -> np.ndarray:
    """The :data:`CONE` records of the cones with their occupied bands only (no free
    pass: ``r_free`` 0, no free rows, no shadow limits)."""
    n = cones.x.shape[0]
    out = np.empty(n, dtype=CONE)
    for c in range(n):
        cone = out[c]
        th = cones.theta[c]
        cone.ax, cone.ay = cones.x[c], cones.y[c]
        cone.ct, cone.st = math.cos(th), math.sin(th)
        cone.right_x, cone.right_y = math.cos(th - beta), math.sin(th - beta)
        cone.left_x, cone.left_y = math.cos(th + beta), math.sin(th + beta)
        cone.r_free, cone.lim_min, cone.n_bins = 0.0, np.inf, 1
        cone.free_lo, cone.free_hi = 1, 0
        cone.band_lo, cone.band_hi = _with_bands(1, 0, bands[c])
        cone.row_lo, cone.row_hi = cone.band_lo, cone.band_hi
    return out


@njit(cache=True, error_model="numpy")
def _float32_limits(tab: np.ndarray, nk: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The shadow limits for the float32 loops (compiled assuming finite values): ``inf``
    as the largest float32, the same decisions since every r is smaller; and each cone's
    smallest and largest limit (of its ``nk[c]`` bins)."""
    n = tab.shape[0]
    lims = np.empty((n, tab.shape[1]), dtype=np.float32)
    lo = np.full(n, np.inf)
    hi = np.full(n, -np.inf)
    for c in range(n):
        for k in range(tab.shape[1]):
            lims[c, k] = min(tab[c, k], _F32_MAX)
            if k < nk[c]:
                lo[c] = min(lo[c], tab[c, k])
                hi[c] = max(hi[c], tab[c, k])
    return lims, lo, hi


@njit(cache=True, error_model="numpy")
def _add_free_pass(
    rec: np.ndarray, cones: ConeArrays, beta: float, g: _Grid, bands: np.ndarray,
    shadowing: bool, lim_lo: np.ndarray, lim_hi: np.ndarray, nk: np.ndarray,
) -> None:  # fmt: skip
    """Complete the records of :func:`_cone_records` with the free pass: its radius
    (``cones.r_free``, with shadowing at most the largest limit), its rows, the rows of
    the whole cone, and the shadow limits' smallest value and count."""
    for c in range(rec.shape[0]):
        cone = rec[c]
        cone.r_free = cones.r_free[c]
        cone.n_bins = nk[c]
        if shadowing:
            cone.r_free = min(cone.r_free, lim_hi[c])
            cone.lim_min = lim_lo[c]
        cone.free_lo, cone.free_hi = _sector_rows(
            cone.ay, cones.theta[c], beta, 0.0, cone.r_free, g
        )
        cone.row_lo, cone.row_hi = _with_bands(cone.free_lo, cone.free_hi, bands[c])


@njit(cache=True, error_model="numpy")
def _cone_row(
    row: np.ndarray, iy: int, yc: float, g: _Grid, cone: Any, ranges: np.ndarray,
    bands: np.ndarray, m: _Model, limits: np.ndarray, shadowed: bool,
) -> int:  # fmt: skip
    """Apply one cone to the grid row iy (centre height yc, m); return the cells updated.
    ``ranges``, ``bands``: the cone's echo ranges and band rows; ``limits``: its shadow
    limits (read only if ``shadowed``)."""
    f = _RowFrame(g.x0, g.res, cone.ax, yc - cone.ay, cone.ct, cone.st)
    n_row = 0
    if iy >= cone.free_lo and iy <= cone.free_hi:
        n_row += _free_pass(row, f, g.nx, cone, m, limits, shadowed)
    if iy >= cone.band_lo and iy <= cone.band_hi:
        n_row += _occ_row(row, iy, f, g.nx, cone, ranges, bands, m, False)
    return n_row


@njit(cache=True, error_model="numpy")
def apply_cones(
    grid: np.ndarray,
    frame: GridFrame,
    cones: ConeArrays,
    model: InverseModel,
    shadowing: bool,
    tab: np.ndarray,
    nk: np.ndarray,
) -> int:
    """Apply cones to a (ny, nx) float32 log-odds grid in place; return cell updates.

    ``cones.ranges`` is (n_cones, K) float64: each cone's echo ranges, ascending, padded
    with ``inf``; ranges >= z_max must already be replaced by ``inf``. The free pass
    covers ``0 < r <= cones.r_free`` and tests the bands of the two nearest echoes only;
    farther bands cannot reach the free region when echoes of one direction are more than
    alpha apart, which extraction guarantees (``min_separation``); the occupied pass
    handles any K.

    ``shadowing``: reflector shadowing; ``tab`` and ``nk`` are the shadow limits of
    :func:`ogm._shadow_kernel.shadow_limits` (``nk[c]`` ray bins), and a free cell of
    cone c is updated only if ``r <= tab[c, bin]``. Without shadowing pass ``tab`` of
    shape (n_cones, 1) and ``nk`` of ones.
    """
    ny, nx = grid.shape
    g = _Grid(frame.x0, frame.y0, frame.res, nx, ny)
    m = _compiled_model(model, False)
    bands = _band_rows(cones, model.beta, m.h, g)
    lims, lim_lo, lim_hi = _float32_limits(tab, nk)
    rec = _cone_records(cones, model.beta, bands)
    _add_free_pass(rec, cones, model.beta, g, bands, shadowing, lim_lo, lim_hi, nk)
    return _apply_rows(grid, g, rec, cones.ranges, bands, m, lims, shadowing)


@njit(cache=True, parallel=True, error_model="numpy")
def _apply_rows(
    grid: np.ndarray, g: _Grid, rec: np.ndarray, ranges: np.ndarray, bands: np.ndarray,
    m: _Model, lims: np.ndarray, shadowing: bool,
) -> int:  # fmt: skip
    """The loop of :func:`apply_cones` over the rows, given the cones' records and band
    rows and their float32 shadow limits.

    One parallel region over rows; each row applies every cone in order, so each cell
    sees its updates in cone order whatever the thread count (bit-identical results).
    Rows are visited in a scattered order (stride coprime to ny) to balance the static
    chunks of prange across threads. (The model and the grid come in as arguments: numba
    rebuilds a NamedTuple inside ``prange`` only from an argument or a direct call.)"""
    n = rec.shape[0]
    ny = g.ny
    stride = _row_stride(ny)
    counts = np.zeros(ny, dtype=np.int64)
    for i in prange(ny):
        iy = (i * stride) % ny
        yc = g.y0 + (iy + 0.5) * g.res
        row = grid[iy]
        acc = 0
        for c in range(n):
            cone = rec[c]
            if iy < cone.row_lo or iy > cone.row_hi:
                continue
            acc += _cone_row(row, iy, yc, g, cone, ranges[c], bands[c], m,
                             lims[c][: cone.n_bins], shadowing)  # fmt: skip
        counts[iy] = acc
    return counts.sum()


@njit(cache=True, error_model="numpy")
def occupied_evidence(
    ev: np.ndarray, frame: GridFrame, cones: ConeArrays, model: InverseModel
) -> None:
    """Shadow pass 1: add every cone's occupied increments (the bands of
    :func:`apply_cones`, same formula) to the float32 grid ``ev`` in place, without
    ``l0`` and without clamping (``model``'s ``l0``, ``lmin``, ``lmax`` and ``l_free`` are
    not used, nor ``cones.r_free``). Rows in parallel, cones in order: bit-identical for
    any thread count (and the sum does not depend on the order of measurements beyond
    float32 rounding, which is fixed by the cone order)."""
    ny, nx = ev.shape
    g = _Grid(frame.x0, frame.y0, frame.res, nx, ny)
    m = _compiled_model(model, True)
    bands = _band_rows(cones, model.beta, m.h, g)
    rec = _cone_records(cones, model.beta, bands)
    _evidence_rows(ev, g, rec, cones.ranges, bands, m)


@njit(cache=True, parallel=True, error_model="numpy")
def _evidence_rows(
    ev: np.ndarray, g: _Grid, rec: np.ndarray, ranges: np.ndarray, bands: np.ndarray,
    m: _Model,
) -> None:  # fmt: skip
    """The loop of :func:`occupied_evidence` over the rows (as :func:`_apply_rows`)."""
    n = rec.shape[0]
    ny = g.ny
    stride = _row_stride(ny)
    for i in prange(ny):
        iy = (i * stride) % ny
        yc = g.y0 + (iy + 0.5) * g.res
        row = ev[iy]
        for c in range(n):
            cone = rec[c]
            if iy < cone.band_lo or iy > cone.band_hi:
                continue
            f = _RowFrame(g.x0, g.res, cone.ax, yc - cone.ay, cone.ct, cone.st)
            _occ_row(row, iy, f, g.nx, cone, ranges[c], bands[c], m, True)
