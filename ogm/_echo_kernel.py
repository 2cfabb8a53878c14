"""Compiled (numba) parts of echo extraction (:mod:`ogm.echoes`, :mod:`ogm.matched`).

Each kernel computes what a NumPy / SciPy step of the original code computed, mostly with
the same floating point operations in the same order, so that the echo tables change by
rounding at most (docs/performance.md gives the measured differences):

- :func:`sosfiltfilt_rows`: ``scipy.signal.sosfiltfilt`` (odd padding, ``sosfilt_zi``
  initial states, the recursion of SciPy's ``_sosfilt``), one row per A-scan.
- :func:`analytic_spectrum`: the one-sided spectrum of an analytic cross-correlation
  (``spec_x * conj(W)``, doubled on positive frequencies), without the temporaries.
- :func:`split_peaks`: :func:`ogm.matched.split_peak` on every detected peak of one
  receiver at once (the pre-screen, the candidate search, the refinement, the amplitudes;
  the three-echo check by the Schur complement of the pair's Gram matrix, one division
  per candidate instead of a 3x3 solve, the same gain up to rounding).

The kernels are serial (no threading layer: no start-up cost, and nothing that could
depend on a thread count); they release the GIL, so :func:`ogm.extract_echoes` runs them
in its worker thread beside the main thread's work.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "analytic_spectrum",
    "sosfiltfilt_rows",
    "split_peaks",
]


#: Rows filtered together by sosfiltfilt_rows: the recursion is sequential in time, so
#: it interleaves independent rows (one SIMD lane each) to hide its latency.
_LANES = 4


@njit(cache=True, nogil=True)
def sosfiltfilt_rows(
    sos: np.ndarray, zi: np.ndarray, x: np.ndarray, padlen: int, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """``out[i] = sosfiltfilt(sos, x[i])`` (odd padding of ``padlen``; ``zi`` =
    ``sosfilt_zi(sos)``), float64; rows in groups of ``_LANES``, each row with the
    operations of SciPy's ``_sosfilt`` in its order."""
    n_rows, n_t = x.shape
    n_sec = sos.shape[0]
    n_ext = n_t + 2 * padlen
    lanes = _LANES
    for blk in range((n_rows + lanes - 1) // lanes):
        r0 = blk * lanes
        nr = min(lanes, n_rows - r0)
        ext = np.zeros((n_ext, lanes))
        for r in range(nr):
            x0 = np.float64(x[r0 + r, 0])
            xl = np.float64(x[r0 + r, n_t - 1])
            for k in range(padlen):  # 2 x[0] - x[padlen - k]
                ext[k, r] = 2.0 * x0 - np.float64(x[r0 + r, padlen - k])
            for k in range(n_t):
                ext[padlen + k, r] = x[r0 + r, k]
            for k in range(padlen):  # 2 x[-1] - x[-2 - k]
                ext[padlen + n_t + k, r] = 2.0 * xl - np.float64(x[r0 + r, n_t - 2 - k])
        z0 = np.empty((n_sec, lanes))
        z1 = np.empty((n_sec, lanes))
        xc = np.empty(lanes)
        for direction in range(2):
            edge = 0 if direction == 0 else n_ext - 1
            for s in range(n_sec):
                for r in range(lanes):
                    z0[s, r] = zi[s, 0] * ext[edge, r]
                    z1[s, r] = zi[s, 1] * ext[edge, r]
            for m in range(n_ext):
                n = m if direction == 0 else n_ext - 1 - m
                for r in range(lanes):
                    xc[r] = ext[n, r]
                for s in range(n_sec):
                    b0, b1, b2 = sos[s, 0], sos[s, 1], sos[s, 2]
                    a1, a2 = sos[s, 4], sos[s, 5]
                    for r in range(lanes):
                        x_cur = xc[r]
                        x_new = b0 * x_cur + z0[s, r]
                        z0[s, r] = b1 * x_cur - a1 * x_new + z1[s, r]
                        z1[s, r] = b2 * x_cur - a2 * x_new
                        xc[r] = x_new
                for r in range(lanes):
                    ext[n, r] = xc[r]
        for r in range(nr):
            for k in range(n_t):
                out[r0 + r, k] = ext[padlen + k, r]


@njit(cache=True, nogil=True)
def analytic_spectrum(
    spec_x: np.ndarray, spec_w: np.ndarray, n: int, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """``out[i]`` = the full length-``n`` spectrum of the analytic signal of the
    correlation with spectrum ``spec_x[i] * conj(spec_w)``: bin 0 (and n/2 for even n)
    once, bins 1 .. (n+1)//2 - 1 doubled, negative frequencies 0."""
    half = (n + 1) // 2
    n_rows = spec_x.shape[0]
    for i in range(n_rows):  # memory-bound: one thread is as fast
        out[i, 0] = spec_x[i, 0] * np.conj(spec_w[0])
        for k in range(1, half):
            p = spec_x[i, k] * np.conj(spec_w[k])
            out[i, k] = 2.0 * p
        if n % 2 == 0:
            out[i, n // 2] = spec_x[i, n // 2] * np.conj(spec_w[n // 2])
        for k in range(n // 2 + 1 if n % 2 == 0 else half, n):
            out[i, k] = 0.0


# ---------------------------------------------------------------- the two-echo fit


@njit(cache=True, inline="always")
def _cmul(ar: float, ai: float, br: float, bi: float) -> tuple[float, float]:
    return ar * br - ai * bi, ar * bi + ai * br


@njit(cache=True, inline="always")
def _rho_at(rho: np.ndarray, d: int) -> complex:
    """rho at an integer lag of any sign (0 beyond the template)."""
    a = d if d >= 0 else -d
    if a >= rho.size:
        return 0j
    v = rho[a]
    return v if d >= 0 else np.conj(v)


@njit(cache=True, inline="always")
def _q2(
    c: np.ndarray, a2: np.ndarray, rho: np.ndarray, den2: np.ndarray, e: float, k1: int,
    k2: int,
) -> float:  # fmt: skip
    """Explained energy of echoes at lags k1 < k2 (ogm.matched._q2); ``a2 = |c|^2``,
    ``den2[d] = e^2 - |rho[d]|^2``."""
    d = k2 - k1
    c1 = c[k1]
    c2 = c[k2]
    if d < rho.size:
        g = rho[d]
        # conj(c1) * conj(g) * c2, real part
        pr, pi = _cmul(c1.real, -c1.imag, g.real, -g.imag)
        re = pr * c2.real - pi * c2.imag
    else:
        re = 0.0
    num = e * (a2[k1] + a2[k2]) - 2.0 * re
    den = den2[d]
    return num / den if den > 0 else -np.inf


@njit(cache=True, nogil=True)
def _third(
    c: np.ndarray, rho: np.ndarray, e: float, a1: int, a2: int, q2: float, sigma2: float,
    lo_sep: int, span: int, step: int, k_noise: float, k_rel: float,
) -> bool:  # fmt: skip
    """ogm.matched._third: does a third echo within ``span`` of the pair explain clearly
    more than the pair? The gain of a third echo at k3 over the pair is computed in
    closed form (Schur complement of the pair's 2x2 Gram matrix G2):
    ``|c[k3] - u^H G2^-1 b|^2 / (e - u^H G2^-1 u)``, ``u = (rho(a1 - k3), rho(a2 - k3))``,
    ``b = (c[a1], c[a2])``; the same number as ``Q3 - Q2`` from the 3x3 solve of the
    original, up to rounding (a non-positive Schur complement is its singular case)."""
    n = c.size
    g = _rho_at(rho, a2 - a1)  # G2 = [[e, conj g], [g, e]]
    det = e * e - (g.real * g.real + g.imag * g.imag)
    if not det > 0:
        return False
    b1 = c[a1]
    b2 = c[a2]
    v1 = (e * b1 - np.conj(g) * b2) / det  # G2^-1 b
    v2 = (e * b2 - g * b1) / det
    best = -np.inf
    found = False
    start = max(1, a1 - span)
    stop = min(n - 1, a2 + span + 1)
    for k3 in range(start, stop, step):
        if abs(k3 - a1) < lo_sep or abs(k3 - a2) < lo_sep:
            continue
        u1 = _rho_at(rho, a1 - k3)
        u2 = _rho_at(rho, a2 - k3)
        w1 = (e * u1 - np.conj(g) * u2) / det  # G2^-1 u
        w2 = (e * u2 - g * u1) / det
        sc = e - (np.conj(u1) * w1 + np.conj(u2) * w2).real
        if not sc > 0:
            return False  # singular (np.linalg.solve raised)
        r = c[k3] - (np.conj(u1) * v1 + np.conj(u2) * v2)
        gain = (r.real * r.real + r.imag * r.imag) / sc
        if not found or gain > best:
            best = gain
            found = True
    if not found:
        return False
    return best > max(k_noise * sigma2, k_rel * q2)


@njit(cache=True, nogil=True)
def _parabola(ym: float, y0: float, yp: float) -> float:
    den = ym - 2.0 * y0 + yp
    if not den < 0:
        return 0.0
    v = 0.5 * (ym - yp) / den
    if v < -0.5:
        v = -0.5
    elif v > 0.5:
        v = 0.5
    return v


@njit(cache=True, nogil=True)
def _split_one(
    c: np.ndarray, a2: np.ndarray, rho: np.ndarray, rho_r: np.ndarray, rho_i: np.ndarray,
    den2: np.ndarray, den3: np.ndarray,
    e: float, width: int, lo_sep: int, hi_sep: int, step: int, index: float,
    height: float, sigma2: float, b_left: float, b_right: float, k_noise: float,
    k_rel: float, screen: float, out: np.ndarray,
) -> bool:  # fmt: skip
    """ogm.matched.split_peak of one peak; on a split, ``out`` = (index_1, |A_1|,
    index_2, |A_2|) and True. ``a2``: scratch of c's length (|c|^2 where needed)."""
    n = c.size
    w = width
    k0 = int(np.rint(index))  # Python's round: half to even
    lo = max(0, k0 - w // 2)
    hi = min(n, k0 + w // 2 + 1)
    if hi <= lo:
        return False
    kp = lo
    amax = abs(c[lo])
    for k in range(lo + 1, hi):
        a = abs(c[k])
        if a > amax:
            amax = a
            kp = k
    if kp - w < 1 or kp + w + hi_sep >= n - 1:
        return False
    ap = abs(c[kp])
    q1 = ap * ap / e
    need = max(k_noise * sigma2, k_rel * q1)
    # pre-screen: the gain of a second echo added to the single one at kp,
    # |c[kp + d] - c[kp] / e rho(d)|^2 / den3[|d|]; the largest one decides. Its squared
    # modulus is taken as re^2 + im^2 (within a few ulp of NumPy's |.|^2) unless the
    # decision is that close, then exactly as NumPy does.
    inv_e = 1.0 / e
    cpr = c[kp].real * inv_e  # numpy's complex / real: times the reciprocal
    cpi = c[kp].imag * inv_e
    lim = screen * need
    add_fast = 0.0
    for d in range(-w, w + hi_sep + 1):
        ad = abs(d)
        if ad < lo_sep:
            continue
        gr = rho_r[ad]
        gi = rho_i[ad] if d >= 0 else -rho_i[ad]
        tr, ti = _cmul(cpr, cpi, gr, gi)
        v = c[kp + d]
        rr = v.real - tr
        ri = v.imag - ti
        a = (rr * rr + ri * ri) / den3[ad]
        if a > add_fast:
            add_fast = a
    if not add_fast > lim * (1.0 + 1e-9):
        if not add_fast > lim * (1.0 - 1e-9):
            return False
        add_max = 0.0
        for d in range(-w, w + hi_sep + 1):
            if abs(d) < lo_sep:
                continue
            g3 = _rho_at(rho, d)
            tr, ti = _cmul(cpr, cpi, g3.real, g3.imag)
            v = c[kp + d]
            ar = abs(complex(v.real - tr, v.imag - ti))
            a = ar * ar / den3[abs(d)]
            if a > add_max:
                add_max = a
        if not add_max > lim:
            return False
    # |c|^2 (as NumPy: |c| squared) on every lag the pair search and refinement read
    for k in range(max(0, kp - w - step - 1), min(n, kp + w // 2 + hi_sep + step + 2)):
        ak = abs(c[k])
        a2[k] = ak * ak
    b_lo = b_left + lo_sep
    b_hi = b_right - lo_sep
    best = -np.inf
    a1 = -1
    a2_ = -1
    first = True
    inside = False
    for k1 in range(kp - w, kp + w // 2 + 1, step):
        # _q2 written out (this loop is most of the fit's time): conj(c1) conj(g) c2
        c1r = c[k1].real
        c1i = -c[k1].imag
        e_a1 = a2[k1]
        in1 = k1 > b_lo
        for dd in range(lo_sep, hi_sep + 1, step):
            k2 = k1 + dd
            if in1 and k2 < b_hi:
                inside = True
                den = den2[dd]
                if den > 0:
                    gr = rho_r[dd]
                    gi = -rho_i[dd]
                    pr = c1r * gr - c1i * gi
                    pi = c1r * gi + c1i * gr
                    re = pr * c[k2].real - pi * c[k2].imag
                    q = (e * (e_a1 + a2[k2]) - 2.0 * re) / den
                else:
                    q = -np.inf
            else:
                q = -np.inf
            if first or q > best:  # np.argmax: the first maximum
                best = q
                a1 = k1
                a2_ = k2
                first = False
    if not inside:
        return False
    # refine on the sample grid
    c1 = a1
    c2 = a2_
    best = -np.inf
    first = True
    for h1 in range(c1 - step, c1 + step + 1):
        for h2 in range(c2 - step, c2 + step + 1):
            ok = (h2 - h1 >= lo_sep) and (h1 >= 1) and (h2 < n - 1) and (h1 > b_lo)
            ok = ok and (h2 < b_hi)
            q = _q2(c, a2, rho, den2, e, h1, h2) if ok else -np.inf
            if first or q > best:
                best = q
                a1 = h1
                a2_ = h2
                first = False
    q2 = best
    if not q2 - q1 > need:
        return False
    # amplitudes (ogm.matched._amplitudes: the first in NumPy, the second in Python
    # complex arithmetic, as there)
    g = _rho_at(rho, a2_ - a1)
    v1 = c[a1]
    v2 = c[a2_]
    ag = abs(g)
    den = e * e - ag * ag
    inv = 1.0 / den
    tr, ti = _cmul(g.real, -g.imag, v2.real, v2.imag)  # conj(g) c2
    x1 = complex((e * v1.real - tr) * inv, (e * v1.imag - ti) * inv)
    tr, ti = _cmul(g.real, g.imag, v1.real, v1.imag)  # g c1
    x2 = complex((e * v2.real - tr) / den, (e * v2.imag - ti) / den)
    amp1 = abs(x1)
    amp2 = abs(x2)
    if not (amp1 >= height and amp2 >= height):
        return False
    if _third(c, rho, e, a1, a2_, q2, sigma2, lo_sep, hi_sep, step, k_noise, k_rel):
        return False
    q0 = _q2(c, a2, rho, den2, e, a1, a2_)
    d1 = _parabola(_q2(c, a2, rho, den2, e, a1 - 1, a2_), q0, _q2(c, a2, rho, den2, e, a1 + 1, a2_))
    d2 = _parabola(_q2(c, a2, rho, den2, e, a1, a2_ - 1), q0, _q2(c, a2, rho, den2, e, a1, a2_ + 1))
    out[0] = a1 + d1
    out[1] = amp1
    out[2] = a2_ + d2
    out[3] = amp2
    return True


@njit(cache=True, nogil=True)
def split_peaks(
    c: np.ndarray, rho: np.ndarray, width: int, lo_sep: int, hi_sep: int, step: int,
    idx: np.ndarray, height: float, sigma2: float, k_noise: float, k_rel: float,
    screen: float,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip  # pragma: no cover - compiled
    """:func:`ogm.matched.split_peak` for each peak ``idx[i]`` (fractional indices of
    ``c``, ascending) with its neighbours as bounds. Returns ``split`` (bool per peak)
    and ``res`` (per peak: index_1, |A_1|, index_2, |A_2| where split)."""
    m = idx.size
    split = np.zeros(m, dtype=np.bool_)
    res = np.zeros((m, 4))
    e = rho[0].real
    n_lag = max(rho.size, width + hi_sep + step + 2)
    den2 = np.empty(n_lag)
    den3 = np.empty(n_lag)
    rho_r = np.zeros(n_lag)  # rho, 0 beyond the template
    rho_i = np.zeros(n_lag)
    rho_r[: rho.size] = rho.real
    rho_i[: rho.size] = rho.imag
    for d in range(n_lag):
        ag = abs(rho[d]) if d < rho.size else 0.0
        den2[d] = e * e - ag * ag
        den3[d] = max(e - ag * ag / e, 1e-300)
    a2 = np.empty(c.size)  # |c|^2, filled where each fit reads it
    for i in range(m):
        left = idx[i - 1] if i > 0 else -np.inf
        right = idx[i + 1] if i + 1 < m else np.inf
        split[i] = _split_one(
            c, a2, rho, rho_r, rho_i, den2, den3, e, width, lo_sep, hi_sep, step, idx[i],
            height, sigma2,
            left, right, k_noise, k_rel, screen, res[i],
        )  # fmt: skip
    return split, res
