"""Compiled inner loop of the synthesis: sum over paths of (near-field) PPM pairs x transfer.

The readable NumPy version is :meth:`gwsim.synthesis.Synthesizer.path_transfer`; the
kernels :func:`sum_pairs` / :func:`sum_pairs_linear_k` compute the same sum without
(paths x pairs x bins) temporaries and are tested against it
(tests/gwsim/test_gwsim_synthesis.py). They evaluate :func:`gwsim.transducer.pair_transfer`
for every path (the near-field sum over the line-force pairs); its far-field limit is
the PPM directivity of :func:`gwsim.transducer.directivity`.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

__all__ = [
    "STENCIL",
    "assemble_linear_k",
    "lagrange_table",
    "node_pair_sums",
    "sum_pairs",
    "sum_pairs_linear_k",
]


#: |x| below which sin(x)/x is its two-term series in :func:`sum_pairs_linear_k`.
SMALL_X = 1e-4


@njit(cache=True, inline="always")
def _add_path(
    acc: np.ndarray, gain: np.ndarray, base: complex, r: int, rows: np.ndarray, p: int,
    f0_bin: int, total: np.ndarray, at_f0: np.ndarray,
) -> None:  # fmt: skip
    """Add path p's pair sum ``acc`` (times the transduction ``gain``, the path's
    ``base`` coefficient and, if ``r >= 0``, the frequency-dependent ``rows[r]``) to
    ``total``; its value at ``f0_bin`` into ``at_f0[p]``."""
    for j in range(acc.shape[0]):
        h = acc[j] * (gain[j] * base)
        if r >= 0:
            h *= rows[r, j]
        total[j] += h
        if j == f0_bin:
            at_f0[p] = h


@njit(cache=True)
def sum_pairs(
    k: np.ndarray,
    gain: np.ndarray,
    amp: np.ndarray,
    dist: np.ndarray,
    sin_tx: np.ndarray,
    sin_rx: np.ndarray,
    fresnel: np.ndarray,
    weight: np.ndarray,
    scalar: np.ndarray,
    row: np.ndarray,
    rows: np.ndarray,
    aperture: float,
    f0_bin: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Sum over paths of the near-field pair transfer, and each path's value at ``f0_bin``.

    Parameters
    ----------
    k, gain : (nb,) wavenumber rad/m and transduction factor of the mode
    amp, dist, sin_tx, sin_rx, fresnel : (np, npair) :class:`gwsim.transducer.PairTerms`
    weight : (np,) attenuation; scalar : (np,) complex coefficient product
    row : (np,) int, -1 or the index into ``rows`` (m, nb) of a frequency-dependent
        coefficient product (welds, diffraction, direct coupling), on top of ``scalar``
    """
    nb = k.shape[0]
    npaths, npair = amp.shape
    half = aperture / 2.0
    total = np.zeros(nb, dtype=np.complex128)
    at_f0 = np.zeros(npaths, dtype=np.complex128)
    acc = np.zeros(nb, dtype=np.complex128)
    for p in range(npaths):
        acc[:] = 0.0
        for q in range(npair):
            a = amp[p, q]
            if a == 0.0:
                continue
            d = dist[p, q]
            st = sin_tx[p, q] * half
            sr = sin_rx[p, q] * half
            fq = fresnel[p, q]
            for j in range(nb):
                if gain[j] == 0.0:
                    continue
                kj = k[j]
                xt = kj * st
                xr = kj * sr
                s1 = 1.0 if xt == 0.0 else math.sin(xt) / xt
                s2 = 1.0 if xr == 0.0 else math.sin(xr) / xr
                ph = kj * d
                acc[j] += (a * s1 * s2 * math.exp(-kj * kj * fq)) * complex(
                    math.cos(ph), -math.sin(ph)
                )
        _add_path(acc, gain, scalar[p] * weight[p], row[p], rows, p, f0_bin, total, at_f0)
    return total, at_f0


@njit(cache=True)
def sum_pairs_linear_k(
    k0: float,
    dk: float,
    gain: np.ndarray,
    amp: np.ndarray,
    dist: np.ndarray,
    sin_tx: np.ndarray,
    sin_rx: np.ndarray,
    fresnel: np.ndarray,
    weight: np.ndarray,
    scalar: np.ndarray,
    row: np.ndarray,
    rows: np.ndarray,
    aperture: float,
    f0_bin: int,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`sum_pairs` for a non-dispersive mode, k_j = k0 + j dk (SH0).

    Every phase is linear in the bin index, so the sines and the propagation phasor are
    advanced from bin to bin by one complex rotation, and the Fresnel Gaussian
    ``exp(-k_j^2 q)`` by two real factors (``g_{j+1} = g_j b_j``, ``b_{j+1} = b_j c``).

    These recurrences run along the bins, so bins cannot share a SIMD vector; pairs can.
    Each non-zero pair of line forces is one lane, up to ``_LANES`` lanes at a time: the
    state of a block of lanes is one flat array with a row of ``_LANES`` values per
    quantity (:func:`_lane_state`), and :func:`_bin_terms` evaluates and advances every
    lane of one bin in one loop that LLVM vectorises (the row stride is a compile-time
    constant, so it can tell the rows apart). Each bin then adds its lanes in pair order,
    block after block: the sums of :func:`sum_pairs`, in its order.
    """
    nb = gain.shape[0]
    npaths, npair = amp.shape
    half = aperture / 2.0
    total = np.zeros(nb, dtype=np.complex128)
    at_f0 = np.zeros(npaths, dtype=np.complex128)
    acc = np.zeros(nb, dtype=np.complex128)
    st = np.empty(_ROWS * _LANES)
    for p in range(npaths):
        acc[:] = 0.0
        q0 = 0
        while q0 < npair:
            n, q0 = _lane_state(
                k0, dk, amp[p], dist[p], 0.0, sin_tx[p], sin_rx[p], fresnel[p], half, q0, st
            )
            for j in range(nb):
                _bin_terms(st, n, np.float64(j))
                if gain[j] != 0.0:
                    sr = acc[j].real
                    si = acc[j].imag
                    for m in range(n):
                        sr += st[_TERM_RE * _LANES + m]
                        si += st[_TERM_IM * _LANES + m]
                    acc[j] = complex(sr, si)
        _add_path(acc, gain, scalar[p] * weight[p], row[p], rows, p, f0_bin, total, at_f0)
    return total, at_f0


#: Lanes (pairs of line forces) of one block of :func:`sum_pairs_linear_k`; a PPM EMAT
#: pair of 6 periods has 144 pairs, so one block.
_LANES = 160
#: Rows of a block (:func:`_lane_state`): 20 of state and the bin's terms (re, im).
_ROWS = 22
_TERM_RE = 20
_TERM_IM = 21


@njit(cache=True)
def _lane_state(
    k0: float, dk: float, amp: np.ndarray, dist: np.ndarray, shift: float, sin_tx: np.ndarray,
    sin_rx: np.ndarray, fresnel: np.ndarray, half: float, q0: int, st: np.ndarray,
) -> tuple[int, int]:  # fmt: skip
    """Bin-0 state of the next (up to ``_LANES``) pairs from ``q0`` on whose amplitude is not
    zero, into ``st``; returns their number and the pair where the next block starts. Each
    pair's distance is taken as ``dist - shift`` (m). Rows of ``_LANES`` values: 0-1 the
    generator-side sinc phasor ``exp(i x_t)`` (re, im) and 2-3 its rotation per bin; 4-7 the
    same for the receiver side (``x_r``); 8-9 the propagation phasor ``exp(-i k d)`` and
    10-11 its rotation; 12-14 the Fresnel factors g, b, c; 15 the amplitude; 16-17 ``x_t``
    at bin 0 and its step per bin; 18-19 ``x_r``'s.
    """
    L = _LANES
    n = 0
    q = q0
    while q < amp.shape[0] and n < L:
        a = amp[q]
        if a != 0.0:
            ht = sin_tx[q] * half
            hr = sin_rx[q] * half
            d = dist[q] - shift
            fq = fresnel[q]
            xt0, dxt = k0 * ht, dk * ht
            xr0, dxr = k0 * hr, dk * hr
            st[0 * L + n] = math.cos(xt0)
            st[1 * L + n] = math.sin(xt0)
            st[2 * L + n] = math.cos(dxt)
            st[3 * L + n] = math.sin(dxt)
            st[4 * L + n] = math.cos(xr0)
            st[5 * L + n] = math.sin(xr0)
            st[6 * L + n] = math.cos(dxr)
            st[7 * L + n] = math.sin(dxr)
            st[8 * L + n] = math.cos(k0 * d)
            st[9 * L + n] = -math.sin(k0 * d)
            st[10 * L + n] = math.cos(dk * d)
            st[11 * L + n] = -math.sin(dk * d)
            st[12 * L + n] = math.exp(-k0 * k0 * fq)
            st[13 * L + n] = math.exp(-fq * (2.0 * k0 * dk + dk * dk))
            st[14 * L + n] = math.exp(-2.0 * fq * dk * dk)
            st[15 * L + n] = a
            st[16 * L + n] = xt0
            st[17 * L + n] = dxt
            st[18 * L + n] = xr0
            st[19 * L + n] = dxr
            n += 1
        q += 1
    return n, q


@njit(cache=True)
def _bin_terms(st: np.ndarray, n: int, j: float) -> None:
    """Every lane's term at bin ``j`` into rows ``_TERM_RE``, ``_TERM_IM`` of ``st``, then
    its state advanced to bin ``j + 1``; no lane depends on another. Near x = 0 the
    rotated phasor's rounding (~1e-16 per bin) would dominate ``sin(x)/x``: there the
    series is used, exact to 1e-17."""
    L = _LANES
    for m in range(n):
        xt = st[16 * L + m] + j * st[17 * L + m]
        xr = st[18 * L + m] + j * st[19 * L + m]
        s1 = 1.0 - xt * xt / 6.0 if abs(xt) < SMALL_X else st[1 * L + m] / xt
        s2 = 1.0 - xr * xr / 6.0 if abs(xr) < SMALL_X else st[5 * L + m] / xr
        f = st[15 * L + m] * s1 * s2 * st[12 * L + m]
        st[_TERM_RE * L + m] = f * st[8 * L + m]
        st[_TERM_IM * L + m] = f * st[9 * L + m]
        # z <- z w for the three phasors
        re = st[0 * L + m]
        im = st[1 * L + m]
        st[0 * L + m] = re * st[2 * L + m] - im * st[3 * L + m]
        st[1 * L + m] = re * st[3 * L + m] + im * st[2 * L + m]
        re = st[4 * L + m]
        im = st[5 * L + m]
        st[4 * L + m] = re * st[6 * L + m] - im * st[7 * L + m]
        st[5 * L + m] = re * st[7 * L + m] + im * st[6 * L + m]
        re = st[8 * L + m]
        im = st[9 * L + m]
        st[8 * L + m] = re * st[10 * L + m] - im * st[11 * L + m]
        st[9 * L + m] = re * st[11 * L + m] + im * st[10 * L + m]
        st[12 * L + m] *= st[13 * L + m]  # g <- g b
        st[13 * L + m] *= st[14 * L + m]  # b <- b c


# ---- the pair sum on coarse frequency nodes (SH0) ----------------------------------------
#: Points of the Lagrange stencil that carries the pair sum from the nodes to every bin.
STENCIL = 8


@functools.lru_cache(maxsize=64)
def lagrange_table(step: int) -> np.ndarray:
    """Weights (step, STENCIL) of the centred Lagrange polynomial through STENCIL nodes.

    Row ``t`` gives the value at bin ``b * step + t`` from the nodes ``b - STENCIL/2 + 1
    ... b + STENCIL/2`` (node i at bin ``i * step``): the nodes around the interval
    ``[b, b + 1)`` that holds the bin. The interpolation error of ``exp(i x k)`` with a
    node spacing of phase ``h = x dk step`` is at most ``prod_i |t - i| h^8 / 8!``,
    ``1.1e-3 h^8`` in the middle interval.
    """
    nodes = np.arange(STENCIL, dtype=np.float64) - (STENCIL // 2 - 1)
    t = np.arange(step, dtype=np.float64) / step
    w = np.ones((step, STENCIL))
    for i in range(STENCIL):
        for m in range(STENCIL):
            if m != i:
                w[:, i] *= (t - nodes[m]) / (nodes[i] - nodes[m])
    w.flags.writeable = False  # shared by every caller (cached)
    return w


@njit(cache=True)
def node_pair_sums(
    k0: float,
    dk: float,
    n_nodes: int,
    amp: np.ndarray,
    dist: np.ndarray,
    sin_tx: np.ndarray,
    sin_rx: np.ndarray,
    fresnel: np.ndarray,
    centre: np.ndarray,
    aperture: float,
) -> np.ndarray:
    """Each path's pair sum without its central phase, on ``n_nodes`` equispaced nodes.

    ``B_p(k) = sum_q a_q sinc(k s_tx) sinc(k s_rx) exp(-k^2 f_q) exp(-i k (d_q - c_p))``
    at ``k = k0 + i dk`` (rad/m), ``c_p = centre[p]`` (m): the near-field pair sum of
    :func:`sum_pairs` times ``exp(i k c_p)``. With ``c_p`` the middle of the path's
    distances, ``B_p`` varies with k on a scale of ``1 / max_q |d_q - c_p|`` (the arrays'
    length, not the path's), so a few dozen nodes carry it over the band. Returns
    (n_paths, n_nodes) complex.
    """
    npaths, npair = amp.shape
    half = aperture / 2.0
    out = np.zeros((npaths, n_nodes), dtype=np.complex128)
    st = np.empty(_ROWS * _LANES)
    for p in range(npaths):
        q0 = 0
        while q0 < npair:
            n, q0 = _lane_state(
                k0, dk, amp[p], dist[p], centre[p], sin_tx[p], sin_rx[p], fresnel[p], half,
                q0, st,
            )  # fmt: skip
            for j in range(n_nodes):
                _bin_terms(st, n, np.float64(j))
                sr = out[p, j].real
                si = out[p, j].imag
                for m in range(n):
                    sr += st[_TERM_RE * _LANES + m]
                    si += st[_TERM_IM * _LANES + m]
                out[p, j] = complex(sr, si)
    return out


@njit(cache=True)
def assemble_linear_k(
    nodes: np.ndarray,
    step: int,
    table: np.ndarray,
    k0: float,
    dk: float,
    centre: np.ndarray,
    gain: np.ndarray,
    scalar: np.ndarray,
    weight: np.ndarray,
    row: np.ndarray,
    rows: np.ndarray,
    f0_bin: int,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`sum_pairs_linear_k`'s sums from the node values of :func:`node_pair_sums`.

    ``nodes[p, i]`` holds ``B_p`` at bin ``(i - STENCIL/2 + 1) * step`` (so that every bin
    has its centred stencil); bin j (``k_j = k0 + j dk``) takes the Lagrange weights
    ``table[j % step]`` (:func:`lagrange_table`) of the STENCIL nodes from ``j // step``
    on, times the central phase ``exp(-i k_j c_p)`` (advanced by one rotation per bin),
    the transduction ``gain``, ``scalar * weight`` and, if ``row[p] >= 0``, ``rows``.
    """
    nb = gain.shape[0]
    npaths = nodes.shape[0]
    total = np.zeros(nb, dtype=np.complex128)
    at_f0 = np.zeros(npaths, dtype=np.complex128)
    for p in range(npaths):
        c = centre[p]
        zr = math.cos(k0 * c)
        zi = -math.sin(k0 * c)
        wr = math.cos(dk * c)
        wi = -math.sin(dk * c)
        base = scalar[p] * weight[p]
        r = row[p]
        for j in range(nb):
            if gain[j] != 0.0:
                b = j // step
                t = j - b * step
                v = 0.0 + 0.0j
                for i in range(STENCIL):
                    v += table[t, i] * nodes[p, b + i]
                h = v * complex(zr, zi) * (gain[j] * base)
                if r >= 0:
                    h *= rows[r, j]
                total[j] += h
                if j == f0_bin:
                    at_f0[p] = h
            re = zr * wr - zi * wi
            zi = zr * wi + zi * wr
            zr = re
    return total, at_f0
