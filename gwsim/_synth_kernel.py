"""Compiled inner loop of the synthesis: sum over paths of (near-field) PPM pairs x transfer.

The readable NumPy version is :meth:`gwsim.synthesis.Synthesizer.path_transfer`; the
kernels :func:`sum_pairs` / :func:`sum_pairs_linear_k` compute the same sum without
(paths x pairs x bins) temporaries and are tested against it
(tests/gwsim/test_gwsim_synthesis.py). They evaluate :func:`gwsim.transducer.pair_transfer`
for every path (the near-field sum over the line-force pairs). The far-field kernels
:func:`sum_paths` / :func:`sum_paths_linear_k` (closed-form directivity, kept for the
benchmarks and as the far-field limit) use the PPM directivity of
:func:`gwsim.transducer.directivity`:

    D(phi, k) = cos(phi) * sinc(k W sin(phi) / 2) * AF(k cos(phi)),
    AF(q) = exp(i c) sin(n a) / (n sin a),  a = (q lambda/2 + pi)/2,
    c = q (n - 1) lambda / 4 - a (n - 1),   n = 2P.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "directivity_scalar",
    "sum_pairs",
    "sum_pairs_linear_k",
    "sum_paths",
    "sum_paths_linear_k",
]


@njit(cache=True)
def directivity_scalar(phi: float, k: float, wavelength: float, n: int, aperture: float) -> complex:
    """One-way PPM EMAT directivity at one angle (rad) and wavenumber (rad/m)."""
    c = math.cos(phi)
    s = math.sin(phi)
    x = k * aperture * s / 2.0
    sinc = 1.0 if x == 0.0 else math.sin(x) / x
    q = k * c
    a = (q * wavelength / 2.0 + math.pi) / 2.0
    cc = q * (n - 1) * wavelength / 4.0 - a * (n - 1)
    sa = math.sin(a)
    if abs(sa) < 1e-12:
        j = round(a / math.pi)
        ratio = n * math.cos(n * j * math.pi) / math.cos(j * math.pi)
    else:
        ratio = math.sin(n * a) / sa
    af = complex(math.cos(cc), math.sin(cc)) * (ratio / n)
    return c * sinc * af


@njit(cache=True)
def sum_paths(
    k: np.ndarray,
    gain: np.ndarray,
    length: np.ndarray,
    dep: np.ndarray,
    arr: np.ndarray,
    weight: np.ndarray,
    scalar: np.ndarray,
    row: np.ndarray,
    rows: np.ndarray,
    wavelength: float,
    n_forces: int,
    aperture: float,
    f0_bin: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Sum of every path's transfer over the bins, and each path's transfer at ``f0_bin``.

    Parameters
    ----------
    k, gain : (nb,) wavenumber rad/m and transduction factor of the mode
    length : (np,) m; dep, arr : (np,) rad, angles from the sensor axis (tx and rx)
    weight : (np,) spreading x attenuation; scalar : (np,) complex coefficient product
    row : (np,) int, -1 or the index into ``rows`` (m, nb) of a frequency-dependent
        coefficient product (welds, diffraction), multiplied on top of ``scalar``
    """
    nb = k.shape[0]
    npaths = length.shape[0]
    total = np.zeros(nb, dtype=np.complex128)
    at_f0 = np.zeros(npaths, dtype=np.complex128)
    for p in range(npaths):
        base = scalar[p] * weight[p]
        lp = length[p]
        for j in range(nb):
            g = gain[j]
            if g == 0.0:
                continue
            kj = k[j]
            h = directivity_scalar(dep[p], kj, wavelength, n_forces, aperture) * directivity_scalar(
                arr[p], kj, wavelength, n_forces, aperture
            )
            h *= g * base * complex(math.cos(kj * lp), -math.sin(kj * lp))
            if row[p] >= 0:
                h *= rows[row[p], j]
            total[j] += h
            if j == f0_bin:
                at_f0[p] = h
    return total, at_f0


#: |x| below which sin(x)/x is its two-term series in :func:`sum_pairs_linear_k`.
SMALL_X = 1e-4
#: |sin a| below which the array-factor ratio is evaluated with direct sines.
NEAR_ZERO = 0.2


@njit(cache=True)
def _ratio(sin_na: float, sin_a: float, a: float, n: int) -> float:
    """sin(n a) / sin(a) with its limit n (-1)^(j (n-1)) at a = j pi."""
    if abs(sin_a) < 1e-12:
        j = round(a / math.pi)
        return n * math.cos(n * j * math.pi) / math.cos(j * math.pi)
    return sin_na / sin_a


@njit(cache=True)
def sum_paths_linear_k(
    k0: float,
    dk: float,
    gain: np.ndarray,
    length: np.ndarray,
    dep: np.ndarray,
    arr: np.ndarray,
    weight: np.ndarray,
    scalar: np.ndarray,
    row: np.ndarray,
    rows: np.ndarray,
    wavelength: float,
    n_forces: int,
    aperture: float,
    f0_bin: int,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`sum_paths` for a non-dispersive mode, k_j = k0 + j dk (SH0).

    Every phase in the directivity and in exp(-i k L) is then linear in the bin index, so
    each sine is advanced from bin to bin by one complex rotation instead of a call to
    sin/cos (rounding drifts by ~1e-16 per bin; a few hundred bins stay within 1e-12).
    The array-factor phase c = -(n - 1) pi / 2 does not depend on k at all.
    """
    nb = gain.shape[0]
    npaths = length.shape[0]
    n = n_forces
    total = np.zeros(nb, dtype=np.complex128)
    at_f0 = np.zeros(npaths, dtype=np.complex128)
    af_phase = complex(math.cos(-(n - 1) * math.pi / 2), math.sin(-(n - 1) * math.pi / 2))
    for p in range(npaths):
        base = scalar[p] * weight[p] * af_phase * af_phase / (n * n)
        ct, st = math.cos(dep[p]), math.sin(dep[p])
        cr, sr = math.cos(arr[p]), math.sin(arr[p])
        pol = ct * cr
        # phases theta(j) = theta0 + j dtheta, carried as unit phasors
        xt0, dxt = k0 * aperture * st / 2.0, dk * aperture * st / 2.0
        xr0, dxr = k0 * aperture * sr / 2.0, dk * aperture * sr / 2.0
        at0, dat = (k0 * ct * wavelength / 2.0 + math.pi) / 2.0, dk * ct * wavelength / 4.0
        ar0, dar = (k0 * cr * wavelength / 2.0 + math.pi) / 2.0, dk * cr * wavelength / 4.0
        lp = length[p]
        zxt = complex(math.cos(xt0), math.sin(xt0))
        wxt = complex(math.cos(dxt), math.sin(dxt))
        zxr = complex(math.cos(xr0), math.sin(xr0))
        wxr = complex(math.cos(dxr), math.sin(dxr))
        zat = complex(math.cos(at0), math.sin(at0))
        wat = complex(math.cos(dat), math.sin(dat))
        znt = complex(math.cos(n * at0), math.sin(n * at0))
        wnt = complex(math.cos(n * dat), math.sin(n * dat))
        zar = complex(math.cos(ar0), math.sin(ar0))
        war = complex(math.cos(dar), math.sin(dar))
        znr = complex(math.cos(n * ar0), math.sin(n * ar0))
        wnr = complex(math.cos(n * dar), math.sin(n * dar))
        zk = complex(math.cos(k0 * lp), -math.sin(k0 * lp))
        wk = complex(math.cos(dk * lp), -math.sin(dk * lp))
        for j in range(nb):
            g = gain[j]
            if g != 0.0:
                xt = xt0 + j * dxt
                xr = xr0 + j * dxr
                sinc_t = 1.0 if xt == 0.0 else zxt.imag / xt
                sinc_r = 1.0 if xr == 0.0 else zxr.imag / xr
                # near a = j pi the ratio sin(na)/sin(a) amplifies the phasors' rounding:
                # there (the phase-matching peak) the sines are evaluated directly
                at = at0 + j * dat
                ar = ar0 + j * dar
                if abs(zat.imag) < NEAR_ZERO:
                    rt = _ratio(math.sin(n * at), math.sin(at), at, n)
                else:
                    rt = znt.imag / zat.imag
                if abs(zar.imag) < NEAR_ZERO:
                    rr = _ratio(math.sin(n * ar), math.sin(ar), ar, n)
                else:
                    rr = znr.imag / zar.imag
                h = base * (pol * sinc_t * sinc_r * rt * rr * g) * zk
                if row[p] >= 0:
                    h *= rows[row[p], j]
                total[j] += h
                if j == f0_bin:
                    at_f0[p] = h
            zxt *= wxt
            zxr *= wxr
            zat *= wat
            znt *= wnt
            zar *= war
            znr *= wnr
            zk *= wk
    return total, at_f0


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
        base = scalar[p] * weight[p]
        for j in range(nb):
            h = acc[j] * (gain[j] * base)
            if row[p] >= 0:
                h *= rows[row[p], j]
            total[j] += h
            if j == f0_bin:
                at_f0[p] = h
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
        base = scalar[p] * weight[p]
        for j in range(nb):
            h = acc[j] * (gain[j] * base)
            if row[p] >= 0:
                h *= rows[row[p], j]
            total[j] += h
            if j == f0_bin:
                at_f0[p] = h
    return total, at_f0
