"""Compiled inner loop of the synthesis: sum over paths of (near-field) PPM pairs x transfer.

The readable NumPy version is :meth:`gwsim.synthesis.Synthesizer.path_transfer`; the
kernels :func:`sum_pairs` / :func:`sum_pairs_linear_k` compute the same sum without
(paths x pairs x bins) temporaries and are tested against it
(tests/gwsim/test_gwsim_synthesis.py). They evaluate :func:`gwsim.transducer.pair_transfer`
for every path (the near-field sum over the line-force pairs); its far-field limit is
the PPM directivity of :func:`gwsim.transducer.directivity`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["sum_pairs", "sum_pairs_linear_k"]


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
    """
    nb = gain.shape[0]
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
            xt0, dxt = k0 * st, dk * st
            xr0, dxr = k0 * sr, dk * sr
            zt = complex(math.cos(xt0), math.sin(xt0))
            wt = complex(math.cos(dxt), math.sin(dxt))
            zr = complex(math.cos(xr0), math.sin(xr0))
            wr = complex(math.cos(dxr), math.sin(dxr))
            zk = complex(math.cos(k0 * d), -math.sin(k0 * d))
            wk = complex(math.cos(dk * d), -math.sin(dk * d))
            g = math.exp(-k0 * k0 * fq)
            b = math.exp(-fq * (2.0 * k0 * dk + dk * dk))
            c = math.exp(-2.0 * fq * dk * dk)
            for j in range(nb):
                if gain[j] != 0.0:
                    xt = xt0 + j * dxt
                    xr = xr0 + j * dxr
                    # near x = 0 the rotated phasor's rounding (~1e-16 per bin) would
                    # dominate sin(x)/x: there the series is exact to 1e-17
                    s1 = 1.0 - xt * xt / 6.0 if abs(xt) < SMALL_X else zt.imag / xt
                    s2 = 1.0 - xr * xr / 6.0 if abs(xr) < SMALL_X else zr.imag / xr
                    acc[j] += (a * s1 * s2 * g) * zk
                zt *= wt
                zr *= wr
                zk *= wk
                g *= b
                b *= c
        _add_path(acc, gain, scalar[p] * weight[p], row[p], rows, p, f0_bin, total, at_f0)
    return total, at_f0
