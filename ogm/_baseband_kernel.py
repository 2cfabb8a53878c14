"""Compiled (numba) peak picking and two-echo fit on a complex baseband (:mod:`ogm.baseband`).

A full-rate sample ``j`` of an analytic signal is ``phase[j] * q(j / D)``: the baseband
sample itself when ``j`` is a multiple of ``D``, else the interpolation of ``2 L`` baseband
samples by the polyphase kernel ``taps`` (:func:`_at`). The kernels read full-rate samples
only where the full-rate reference (:func:`ogm.echoes.find_peaks_refined`,
:func:`ogm._echo_kernel.split_peaks`) decides something:

- :func:`baseband_peaks`: the local maxima of the baseband envelope (at least half the
  threshold), each climbed to the full-rate local maximum next to it, then the threshold,
  the minimum distance (the rule of ``scipy.signal.find_peaks``: the highest peak first,
  its neighbours closer than ``distance`` removed) and the parabolic refinement, as the
  reference does on the full-rate envelope.
- :func:`baseband_split_peaks`: :func:`ogm.matched.split_peak` on every peak of one
  receiver, with the full-rate matched-filter output computed lazily (each sample once,
  when first read). Its pre-screen is taken on the baseband samples first: clearly below
  (half the margin) or above the margin decides at once; only in between is it taken on
  every full-rate sample, as the reference does.
- :func:`window_max`: the full-rate envelope maximum of a window (the direct signal).

The kernels are serial and release the GIL.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["baseband_peaks", "baseband_split_peaks", "window_max"]


@njit(cache=True, nogil=True, inline="always")
def _interp(q: np.ndarray, taps: np.ndarray, d: int, j: int) -> complex:
    """``q(j / d)``: the baseband at full-rate sample ``j`` (periodic in ``q.size``)."""
    m = q.size
    m0 = j // d
    r = j - m0 * d
    if r == 0:
        return q[m0 % m]
    nt = taps.shape[1]
    base = m0 - nt // 2 + 1
    acc = 0j
    if base >= 0 and base + nt <= m:
        for t in range(nt):
            acc += taps[r, t] * q[base + t]
    else:
        for t in range(nt):
            acc += taps[r, t] * q[(base + t) % m]
    return acc


@njit(cache=True, nogil=True)
def window_max(q: np.ndarray, taps: np.ndarray, d: int, lo: int, hi: int) -> float:
    """Largest full-rate envelope ``|q(j / d)|`` over ``lo <= j < hi`` (0 when empty)."""
    best = 0.0
    for j in range(lo, hi):
        v = abs(_interp(q, taps, d, j))
        if v > best:
            best = v
    return best


@njit(cache=True, nogil=True)
def _env(q: np.ndarray, taps: np.ndarray, d: int, j: int, level: float) -> float:
    return abs(_interp(q, taps, d, j)) / level


@njit(cache=True, nogil=True)
def baseband_peaks(
    q: np.ndarray, taps: np.ndarray, d: int, n_t: int, level: float, start: int,
    height: float, distance: int,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip  # pragma: no cover - compiled
    """Refined envelope peaks of one record from its baseband ``q``: the peaks of
    :func:`ogm.echoes.find_peaks_refined` on the full-rate envelope ``|q(j / d)| / level``
    (``j`` from ``start`` to ``n_t - 1``, at or above ``height``, at least ``distance``
    samples apart). Returns fractional full-rate indices (``k + delta``) and the refined
    peak values, by index."""
    m = q.size
    lo_j = start + 1  # the reference never reports the first or last sample of its segment
    hi_j = n_t - 2
    nk = 0
    js = np.empty(m, dtype=np.int64)
    ym = np.empty(m)
    y0 = np.empty(m)
    yp = np.empty(m)
    if hi_j < lo_j:
        return np.empty(0), np.empty(0)
    m_lo = max(1, lo_j // d - 1)
    m_hi = min(m - 2, hi_j // d + 1)
    floor = 0.5 * height * level  # a full-rate peak is well above its baseband samples'
    for mc in range(m_lo, m_hi + 1):
        e0 = abs(q[mc])
        if e0 < floor:
            continue
        el = abs(q[mc - 1])
        er = abs(q[mc + 1])
        if e0 < el or e0 < er:
            continue
        den = el - 2.0 * e0 + er
        off = 0.5 * (el - er) / den if den < 0 else 0.0
        j = int(np.rint(d * (mc + off)))
        j = min(max(j, lo_j), hi_j)
        c0 = _env(q, taps, d, j, level)
        cl = _env(q, taps, d, j - 1, level)
        cr = _env(q, taps, d, j + 1, level)
        ok = True
        while True:  # climb to the full-rate local maximum
            if cr > c0:
                if j + 1 > hi_j:
                    ok = False
                    break
                j += 1
                cl = c0
                c0 = cr
                cr = _env(q, taps, d, j + 1, level)
            elif cl > c0:
                if j - 1 < lo_j:
                    ok = False
                    break
                j -= 1
                cr = c0
                c0 = cl
                cl = _env(q, taps, d, j - 1, level)
            else:
                break
        if not ok or not c0 >= height:
            continue
        dup = False
        for i in range(nk):
            if js[i] == j:
                dup = True
                break
        if dup:
            continue
        js[nk] = j
        ym[nk] = cl
        y0[nk] = c0
        yp[nk] = cr
        nk += 1
    order = np.argsort(js[:nk])
    pj = js[:nk][order]
    pm = ym[:nk][order]
    p0 = y0[:nk][order]
    pp = yp[:nk][order]
    keep = np.ones(nk, dtype=np.bool_)
    if distance > 1 and nk > 1:  # scipy.signal._peak_finding_utils._select_by_peak_distance
        prio = np.argsort(p0, kind="mergesort")
        for ii in range(nk - 1, -1, -1):
            jj = prio[ii]
            if not keep[jj]:
                continue
            k = jj - 1
            while k >= 0 and pj[jj] - pj[k] < distance:
                keep[k] = False
                k -= 1
            k = jj + 1
            while k < nk and pj[k] - pj[jj] < distance:
                keep[k] = False
                k += 1
    n_out = 0
    for i in range(nk):
        if keep[i]:
            n_out += 1
    idx = np.empty(n_out)
    amp = np.empty(n_out)
    o = 0
    for i in range(nk):
        if not keep[i]:
            continue
        den = pm[i] - 2.0 * p0[i] + pp[i]
        off = 0.5 * (pm[i] - pp[i]) / den if den < 0 else 0.0
        off = min(max(off, -0.5), 0.5)
        idx[o] = pj[i] + off
        amp[o] = p0[i] - 0.25 * (pm[i] - pp[i]) * off
        o += 1
    return idx, amp


# ---------------------------------------------------------------- the two-echo fit


@njit(cache=True, nogil=True, inline="always")
def _fill(
    cache: np.ndarray, have: np.ndarray, a2c: np.ndarray, q: np.ndarray, taps: np.ndarray,
    phase: np.ndarray, d: int, k: int,
) -> None:  # fmt: skip
    """Make ``cache[k]`` (the output) and ``a2c[k]`` (its squared modulus) valid."""
    if not have[k]:
        v = phase[k] * _interp(q, taps, d, k)
        cache[k] = v
        a = abs(v)
        a2c[k] = a * a
        have[k] = True


@njit(cache=True, nogil=True, inline="always")
def _c(
    cache: np.ndarray, have: np.ndarray, a2c: np.ndarray, q: np.ndarray, taps: np.ndarray,
    phase: np.ndarray, d: int, k: int,
) -> complex:  # fmt: skip
    """Full-rate matched-filter output at ``k`` (computed once, then read)."""
    _fill(cache, have, a2c, q, taps, phase, d, k)
    return cache[k]


@njit(cache=True, nogil=True, inline="always")
def _a2(
    cache: np.ndarray, have: np.ndarray, a2c: np.ndarray, q: np.ndarray, taps: np.ndarray,
    phase: np.ndarray, d: int, k: int,
) -> float:  # fmt: skip
    _fill(cache, have, a2c, q, taps, phase, d, k)
    return a2c[k]


@njit(cache=True, nogil=True, inline="always")
def _q2f(
    cache: np.ndarray, a2c: np.ndarray, rho_r: np.ndarray, rho_i: np.ndarray,
    den2: np.ndarray, e: float, k1: int, k2: int,
) -> float:  # fmt: skip
    """:func:`_q2` on filled samples (``rho_r``, ``rho_i``: rho, 0 beyond the template)."""
    dd = k2 - k1
    den = den2[dd]
    if not den > 0:
        return -np.inf
    c1 = cache[k1]
    c2 = cache[k2]
    gr = rho_r[dd]
    gi = -rho_i[dd]
    c1r = c1.real
    c1i = -c1.imag
    pr = c1r * gr - c1i * gi
    pi = c1r * gi + c1i * gr
    re = pr * c2.real - pi * c2.imag
    return (e * (a2c[k1] + a2c[k2]) - 2.0 * re) / den


@njit(cache=True, inline="always")
def _rho_at(rho: np.ndarray, dd: int) -> complex:
    a = dd if dd >= 0 else -dd
    if a >= rho.size:
        return 0j
    v = rho[a]
    return v if dd >= 0 else np.conj(v)


@njit(cache=True, nogil=True)
def _q2(
    cache: np.ndarray, have: np.ndarray, a2c: np.ndarray, q: np.ndarray, taps: np.ndarray,
    phase: np.ndarray, d: int, rho: np.ndarray, den2: np.ndarray, e: float, k1: int, k2: int,
) -> float:  # fmt: skip
    """Explained energy of echoes at lags k1 < k2 (ogm.matched._q2)."""
    dd = k2 - k1
    c1 = _c(cache, have, a2c, q, taps, phase, d, k1)
    c2 = _c(cache, have, a2c, q, taps, phase, d, k2)
    re = 0.0
    if dd < rho.size:
        re = (np.conj(c1) * np.conj(rho[dd]) * c2).real
    a_1 = _a2(cache, have, a2c, q, taps, phase, d, k1)
    num = e * (a_1 + _a2(cache, have, a2c, q, taps, phase, d, k2))
    num -= 2.0 * re
    den = den2[dd]
    return num / den if den > 0 else -np.inf


@njit(cache=True, nogil=True)
def _parabola(ym: float, y0: float, yp: float) -> float:
    den = ym - 2.0 * y0 + yp
    if not den < 0:
        return 0.0
    return min(max(0.5 * (ym - yp) / den, -0.5), 0.5)


@njit(cache=True, nogil=True)
def _split_one(
    cache: np.ndarray, have: np.ndarray, a2c: np.ndarray, q: np.ndarray, taps: np.ndarray,
    phase: np.ndarray, d: int, n: int, rho: np.ndarray, rho_r: np.ndarray, rho_i: np.ndarray,
    den2: np.ndarray, den3: np.ndarray, e: float,
    width: int, lo_sep: int, hi_sep: int, step: int, index: float, height: float,
    sigma2: float, b_left: float, b_right: float, k_noise: float, k_rel: float,
    screen: float, out: np.ndarray,
) -> bool:  # fmt: skip
    """ogm.matched.split_peak of one peak on the lazily computed full-rate output."""
    w = width
    k0 = int(np.rint(index))
    lo = max(0, k0 - w // 2)
    hi = min(n, k0 + w // 2 + 1)
    if hi <= lo:
        return False
    # kp = argmax |c[lo:hi]|: the largest baseband sample of the window, climbed on
    # full-rate samples within it (the window holds one peak of |c|)
    kp = lo
    best = -1.0
    for mc in range((lo + d - 1) // d, (hi - 1) // d + 1):
        v = abs(q[mc])
        if v > best:
            best = v
            kp = mc * d
    if best < 0:
        kp = lo
    vp = abs(_c(cache, have, a2c, q, taps, phase, d, kp))
    while True:
        moved = False
        if kp + 1 < hi:
            v = abs(_c(cache, have, a2c, q, taps, phase, d, kp + 1))
            if v > vp:
                kp += 1
                vp = v
                moved = True
        if not moved and kp - 1 >= lo:
            v = abs(_c(cache, have, a2c, q, taps, phase, d, kp - 1))
            if v > vp:
                kp -= 1
                vp = v
                moved = True
        if not moved:
            break
    if kp - w < 1 or kp + w + hi_sep >= n - 1:
        return False
    cp = _c(cache, have, a2c, q, taps, phase, d, kp)
    q1 = vp * vp / e
    need = max(k_noise * sigma2, k_rel * q1)
    lim = screen * need
    # pre-screen on the baseband samples, then (undecided) on every full-rate sample
    add = 0.0
    for mc in range((kp - w + d - 1) // d, (kp + w + hi_sep) // d + 1):
        dd = mc * d - kp
        if abs(dd) < lo_sep:
            continue
        g3 = _rho_at(rho, dd)
        v = _c(cache, have, a2c, q, taps, phase, d, mc * d) - (cp / e) * g3
        a = (v.real * v.real + v.imag * v.imag) / den3[abs(dd)]
        if a > add:
            add = a
    if not add > 0.5 * lim:
        return False
    if not add > lim:
        for dd in range(-w, w + hi_sep + 1):
            if abs(dd) < lo_sep:
                continue
            g3 = _rho_at(rho, dd)
            v = _c(cache, have, a2c, q, taps, phase, d, kp + dd) - (cp / e) * g3
            a = (v.real * v.real + v.imag * v.imag) / den3[abs(dd)]
            if a > add:
                add = a
        if not add > lim:
            return False
    b_lo = b_left + lo_sep
    b_hi = b_right - lo_sep
    # the samples the coarse pair search reads, then the search on them
    k1_last = kp - w + step * ((w + w // 2) // step)
    dd_last = lo_sep + step * ((hi_sep - lo_sep) // step)
    for k1 in range(kp - w, k1_last + 1, step):
        _fill(cache, have, a2c, q, taps, phase, d, k1)
    for k2 in range(kp - w + lo_sep, k1_last + dd_last + 1, step):
        _fill(cache, have, a2c, q, taps, phase, d, k2)
    best = -np.inf
    a1 = -1
    a2 = -1
    first = True
    inside = False
    for k1 in range(kp - w, kp + w // 2 + 1, step):
        # _q2f written out (this loop is most of the fit's time)
        c1r = cache[k1].real
        c1i = -cache[k1].imag
        e_a1 = a2c[k1]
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
                    c2 = cache[k2]
                    qv = (e * (e_a1 + a2c[k2]) - 2.0 * (pr * c2.real - pi * c2.imag)) / den
                else:
                    qv = -np.inf
            else:
                qv = -np.inf
            if first or qv > best:
                best = qv
                a1 = k1
                a2 = k2
                first = False
    if not inside:
        return False
    c1 = a1
    c2 = a2
    for h in range(max(0, c1 - step - 1), min(n, c1 + step + 2)):
        _fill(cache, have, a2c, q, taps, phase, d, h)
    for h in range(max(0, c2 - step - 1), min(n, c2 + step + 2)):
        _fill(cache, have, a2c, q, taps, phase, d, h)
    best = -np.inf
    first = True
    for h1 in range(c1 - step, c1 + step + 1):
        for h2 in range(c2 - step, c2 + step + 1):
            ok = (h2 - h1 >= lo_sep) and (h1 >= 1) and (h2 < n - 1) and (h1 > b_lo)
            ok = ok and (h2 < b_hi)
            qv = _q2f(cache, a2c, rho_r, rho_i, den2, e, h1, h2) if ok else -np.inf
            if first or qv > best:
                best = qv
                a1 = h1
                a2 = h2
                first = False
    q2 = best
    if not q2 - q1 > need:
        return False
    g = _rho_at(rho, a2 - a1)
    v1 = _c(cache, have, a2c, q, taps, phase, d, a1)
    v2 = _c(cache, have, a2c, q, taps, phase, d, a2)
    ag = abs(g)
    den = e * e - ag * ag
    x1 = (e * v1 - np.conj(g) * v2) / den
    x2 = (e * v2 - g * v1) / den
    amp1 = abs(x1)
    amp2 = abs(x2)
    if not (amp1 >= height and amp2 >= height):
        return False
    if _third(cache, have, a2c, q, taps, phase, d, n, rho, e, a1, a2, q2, sigma2, lo_sep, hi_sep,
              step, k_noise, k_rel):  # fmt: skip
        return False
    q0 = _q2(cache, have, a2c, q, taps, phase, d, rho, den2, e, a1, a2)
    d1 = _parabola(
        _q2(cache, have, a2c, q, taps, phase, d, rho, den2, e, a1 - 1, a2), q0,
        _q2(cache, have, a2c, q, taps, phase, d, rho, den2, e, a1 + 1, a2),
    )  # fmt: skip
    d2 = _parabola(
        _q2(cache, have, a2c, q, taps, phase, d, rho, den2, e, a1, a2 - 1), q0,
        _q2(cache, have, a2c, q, taps, phase, d, rho, den2, e, a1, a2 + 1),
    )  # fmt: skip
    out[0] = a1 + d1
    out[1] = amp1
    out[2] = a2 + d2
    out[3] = amp2
    return True


@njit(cache=True, nogil=True)
def _third(
    cache: np.ndarray, have: np.ndarray, a2c: np.ndarray, q: np.ndarray, taps: np.ndarray,
    phase: np.ndarray, d: int, n: int, rho: np.ndarray, e: float, a1: int, a2: int, q2: float,
    sigma2: float,
    lo_sep: int, span: int, step: int, k_noise: float, k_rel: float,
) -> bool:  # fmt: skip
    """ogm._echo_kernel._third on the lazily computed output."""
    g = _rho_at(rho, a2 - a1)
    det = e * e - (g.real * g.real + g.imag * g.imag)
    if not det > 0:
        return False
    b1 = _c(cache, have, a2c, q, taps, phase, d, a1)
    b2 = _c(cache, have, a2c, q, taps, phase, d, a2)
    v1 = (e * b1 - np.conj(g) * b2) / det
    v2 = (e * b2 - g * b1) / det
    best = -np.inf
    found = False
    for k3 in range(max(1, a1 - span), min(n - 1, a2 + span + 1), step):
        if abs(k3 - a1) < lo_sep or abs(k3 - a2) < lo_sep:
            continue
        u1 = _rho_at(rho, a1 - k3)
        u2 = _rho_at(rho, a2 - k3)
        w1 = (e * u1 - np.conj(g) * u2) / det
        w2 = (e * u2 - g * u1) / det
        sc = e - (np.conj(u1) * w1 + np.conj(u2) * w2).real
        if not sc > 0:
            return False
        r = _c(cache, have, a2c, q, taps, phase, d, k3) - (np.conj(u1) * v1 + np.conj(u2) * v2)
        gain = (r.real * r.real + r.imag * r.imag) / sc
        if not found or gain > best:
            best = gain
            found = True
    if not found:
        return False
    return best > max(k_noise * sigma2, k_rel * q2)


@njit(cache=True, nogil=True)
def baseband_split_peaks(
    q: np.ndarray, taps: np.ndarray, phase: np.ndarray, d: int, n_t: int, rho: np.ndarray,
    width: int, lo_sep: int, hi_sep: int, step: int, idx: np.ndarray, height: float,
    sigma2: float, k_noise: float, k_rel: float, screen: float,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip  # pragma: no cover - compiled
    """:func:`ogm._echo_kernel.split_peaks` on the matched filter's baseband ``q`` (full
    rate ``phase[j] q(j / d)``, ``n_t`` samples). Returns ``split`` and ``res`` as it."""
    m = idx.size
    split = np.zeros(m, dtype=np.bool_)
    res = np.zeros((m, 4))
    if m == 0:
        return split, res
    e = rho[0].real
    n_lag = max(rho.size, width + hi_sep + step + 2)
    den2 = np.empty(n_lag)
    den3 = np.empty(n_lag)
    for k in range(n_lag):
        ag = abs(rho[k]) if k < rho.size else 0.0
        den2[k] = e * e - ag * ag
        den3[k] = max(e - ag * ag / e, 1e-300)
    rho_r = np.zeros(n_lag)  # rho, 0 beyond the template
    rho_i = np.zeros(n_lag)
    rho_r[: rho.size] = rho.real
    rho_i[: rho.size] = rho.imag
    cache = np.empty(n_t, dtype=np.complex128)
    a2c = np.empty(n_t)
    have = np.zeros(n_t, dtype=np.bool_)
    for i in range(m):
        left = idx[i - 1] if i > 0 else -np.inf
        right = idx[i + 1] if i + 1 < m else np.inf
        split[i] = _split_one(
            cache, have, a2c, q, taps, phase, d, n_t, rho, rho_r, rho_i, den2, den3, e, width,
            lo_sep, hi_sep,
            step, idx[i], height, sigma2, left, right, k_noise, k_rel, screen, res[i],
        )  # fmt: skip
    return split, res
