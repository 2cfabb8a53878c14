"""Matched filtering with the reference echo, and the two-echo fit of merged peaks.

When the dataset carries a ``reference`` echo (the pulse-echo A-scan of a straight edge
``reference_distance`` away, docs/design.md, "Amplitude unit"; for measured data, a
calibration edge), the
received echoes have its shape: same excitation, same transducer response, SH0 is not
dispersive. The A-scan is then modelled near each detection as a sum of shifted,
phase-rotated copies of the reference,

    x(t) ~ sum_k Re( A_k s_a(t - tau_k) ),

``s_a`` the analytic reference, ``A_k`` complex amplitudes in reference units (the
reference echo itself is ``A = 1, tau = 0``), ``tau_k`` the delays relative to it (an echo
with ``tau = 0`` arrives at ``t_ref = 2 reference_distance / c_g``). With the analytic
matched-filter output ``c(tau) = analytic( sum_t x(t) s(t - tau) )`` and the analytic
autocorrelation ``rho`` of the reference, ``c(tau) = sum_k A_k rho(tau - tau_k)``: the
least-squares amplitudes of given delays solve ``G A = c`` with ``G_ij = rho(tau_i -
tau_j)``, and the delays maximise the explained energy ``Q = c^H G^-1 c`` (the maximum
likelihood estimate in white noise; e.g. Kay, *Fundamentals of Statistical Signal
Processing: Estimation Theory*, 1993, section 7.10, example of multiple sinusoids /
delays; in ultrasonic NDE, the model-based separation of overlapping echoes of
Demirli & Saniie, IEEE Trans. UFFC 48(3), 2001).

One echo: ``Q1 = |c(tau)|^2 / rho(0)``, maximal at the peak of ``|c|``, the matched filter.
Two echoes (a merged peak: a specular echo and a multipath arrival a fraction of a burst
later, e.g. the edge echo and the edge + side-wall path of a corridor): the pair
``(tau_1 < tau_2)`` near the peak that maximises ``Q2``. The pair replaces the single echo
only if it explains clearly more than one echo does: ``Q2 - Q1 > max(k_n sigma^2,
k_r Q1)`` (``sigma^2``, the noise power in the same units, from the median of ``|c|^2``;
the relative term guards against the small shape mismatch of oblique echoes), with both
amplitudes above the detection threshold, and only if a third echo would not explain
clearly more again (then the cluster is not a pair). The first arrival of a reflector is
the specular one (the shortest path), so the earlier component gives its range
(:func:`ogm.echoes.extract_echoes` keeps it, and only where the other receiver agrees).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Template", "analytic_xcorr", "make_template", "noise_power", "split_peak"]

#: Noise factor of the two-echo test: Q2 - Q1 must exceed K_NOISE sigma^2 (about 5 sigma
#: for the 4 extra real parameters, two amplitude components, a delay and the search).
K_NOISE = 30.0
#: Relative factor of the two-echo test: Q2 - Q1 must exceed K_REL Q1.
K_REL = 0.02
#: Pre-screen of split_peak: skip the pair search when adding one echo to the single
#: one gains less than this fraction of the test's margin.
SCREEN = 0.25
#: Smallest separation of a resolved pair, in units of the template's half-power width.
MIN_SEP = 0.5
#: Largest separation searched, same units (beyond it the two peaks are apart anyway).
MAX_SEP = 1.5


def analytic_xcorr(
    x: np.ndarray, templates: list[np.ndarray], shifts: list[int] | None = None
) -> list[np.ndarray]:
    """Analytic cross-correlations ``c[j] = analytic(sum_m x[j - shift + m] w[m])`` of
    ``x`` (last axis time) with each template ``w``, for ``j = 0 .. T-1`` (lag ``j -
    shift``, which may be negative); one zero-padded FFT of ``x`` (no circular wrap)
    shared by all; the analytic signal by removing negative frequencies and doubling
    positive ones."""
    return _analytic_xcorr(x, templates, shifts, numpy_fft=False)


def _analytic_xcorr(
    x: np.ndarray, templates: list[np.ndarray], shifts: list[int] | None, *, numpy_fft: bool
) -> list[np.ndarray]:
    """:func:`analytic_xcorr` with SciPy's FFT (the full-rate reference) or NumPy's (the
    baseband path, which imports no SciPy; the same up to rounding)."""
    from .baseband import fast_len

    x = np.asarray(x, dtype=np.float64)
    ws = [np.asarray(w, dtype=np.float64) for w in templates]
    sh = list(shifts) if shifts is not None else [0] * len(ws)
    n_t = x.shape[-1]
    # scipy.fft.next_fast_len(..., real=False)
    n = fast_len(n_t + max(w.size for w in ws) + max(abs(v) for v in sh), (2, 3, 5, 7, 11))
    if numpy_fft:
        spec_x = np.fft.rfft(x, n, axis=-1)
        ifft = _analytic_ifft_np
    else:
        from scipy import fft as sfft

        spec_x = sfft.rfft(x, n, axis=-1, workers=-1)
        ifft = _analytic_ifft
    out = []
    for w, shift in zip(ws, sh, strict=True):
        z = ifft(spec_x, np.fft.rfft(w, n) if numpy_fft else sfft.rfft(w, n), n)
        c = np.empty((*z.shape[:-1], n_t), dtype=np.complex128)
        if shift > 0:  # lags -shift .. n_t - 1 - shift; negative ones wrap to the end
            m = min(shift, n_t)
            c[..., :m] = z[..., n - shift : n - shift + m]
            c[..., m:] = z[..., : n_t - m]
        else:
            c[...] = z[..., -shift : n_t - shift]
        out.append(c)
    return out


def _analytic_ifft(spec_x: np.ndarray, spec_w: np.ndarray, n: int) -> np.ndarray:
    """``ifft`` (length n, last axis) of the analytic spectrum of the correlation with
    spectrum ``spec_x * conj(spec_w)``: bin 0 (and n/2 for even n) once, bins 1 ..
    (n+1)//2 - 1 doubled, negative frequencies zero (:func:`ogm._echo_kernel.
    analytic_spectrum`, one pass without temporaries)."""
    from scipy import fft as sfft

    from ._echo_kernel import analytic_spectrum

    lead = spec_x.shape[:-1]
    sx = np.ascontiguousarray(spec_x.reshape(-1, spec_x.shape[-1]))
    full = np.empty((sx.shape[0], n), dtype=np.complex128)
    analytic_spectrum(sx, np.ascontiguousarray(spec_w, dtype=np.complex128), n, full)
    z = sfft.ifft(full, axis=-1, workers=-1, overwrite_x=True)
    return np.asarray(z).reshape(*lead, n)


def _analytic_ifft_np(spec_x: np.ndarray, spec_w: np.ndarray, n: int) -> np.ndarray:
    """:func:`_analytic_ifft` with NumPy's FFT (no compiled kernel, no SciPy)."""
    half = (n + 1) // 2
    full = np.zeros((*spec_x.shape[:-1], n), dtype=np.complex128)
    prod = spec_x[..., : n // 2 + 1] * np.conj(spec_w[: n // 2 + 1])
    full[..., 0] = prod[..., 0]
    full[..., 1:half] = 2.0 * prod[..., 1:half]
    if n % 2 == 0:
        full[..., n // 2] = prod[..., n // 2]
    return np.fft.ifft(full, axis=-1)


@dataclass(frozen=True)
class Template:
    """The band-passed reference echo as a matched-filter template.

    Attributes
    ----------
    wave : (M,) float64
        The reference, band-passed, cropped to where it is above 1e-3 of its peak.
    offset : int
        Sample of the reference's own record where ``wave`` starts.
    t_ref : float
        s, arrival time of the reference echo, ``2 reference_distance / c_g``.
    rho : (M,) complex128
        Analytic autocorrelation ``rho[d]``, lags d = 0 .. M-1 samples
        (``rho[-d] = conj(rho[d])``); ``rho[0]`` is the energy.
    width : int
        Samples, full width of ``|rho|`` at half its peak power (-3 dB).
    """

    wave: np.ndarray
    offset: int
    t_ref: float
    rho: np.ndarray
    width: int

    @property
    def energy(self) -> float:
        return float(self.rho[0].real)

    @property
    def grid(self) -> tuple[int, int, int]:
        """Samples: smallest and largest separation of a pair (``MIN_SEP``, ``MAX_SEP``
        widths) and the step of the coarse delay search (a 40th of a width)."""
        lo_sep = max(2, int(round(MIN_SEP * self.width)))
        return lo_sep, max(lo_sep + 1, int(round(MAX_SEP * self.width))), max(1, self.width // 40)

    def shift(self, fs: float) -> int:
        """Samples by which :func:`analytic_xcorr` shifts ``c`` so that index j is the
        arrival at ``t0 + j / fs`` (up to the fraction kept in :meth:`arrival`)."""
        return int(round(self.t_ref * fs)) - self.offset

    def arrival(self, index: np.ndarray | float, t0: float, fs: float) -> np.ndarray:
        """Arrival time (s) of an echo at (fractional) index ``index`` of ``c`` computed
        with :meth:`shift`, for a record starting at ``t0`` sampled at ``fs``."""
        frac = self.t_ref - round(self.t_ref * fs) / fs
        return np.asarray(t0 + np.asarray(index) / fs + frac)


def make_template(reference_bp: np.ndarray, t_ref: float, *, numpy_fft: bool = False) -> Template:
    """:class:`Template` of a band-passed reference A-scan (from t = 0); ``numpy_fft``:
    its autocorrelation with NumPy's FFT instead of SciPy's (no SciPy import)."""
    r = np.asarray(reference_bp, dtype=np.float64)
    a = np.abs(r)
    k = np.nonzero(a >= 1e-3 * a.max())[0]
    lo, hi = int(k[0]), int(k[-1]) + 1
    wave = r[lo:hi].copy()
    (rho,) = _analytic_xcorr(wave, [wave], None, numpy_fft=numpy_fft)
    p = np.abs(rho) ** 2
    above = np.nonzero(p >= 0.5 * p[0])[0]
    width = 2 * int(above[-1]) + 1 if above.size else 1
    return Template(wave=wave, offset=lo, t_ref=float(t_ref), rho=rho, width=width)


def _rho(tpl: Template, d: np.ndarray) -> np.ndarray:
    """rho at integer lags d >= 0 (0 beyond the template)."""
    out = np.zeros(d.shape, dtype=np.complex128)
    ok = d < tpl.rho.size
    out[ok] = tpl.rho[d[ok]]
    return out


def _q2(c: np.ndarray, tpl: Template, k1: np.ndarray, k2: np.ndarray) -> np.ndarray:
    """Explained energy of echoes at integer lags k1 < k2 (arrays, broadcast)."""
    e = tpl.energy
    g = _rho(tpl, k2 - k1)
    c1, c2 = c[k1], c[k2]
    num = e * (np.abs(c1) ** 2 + np.abs(c2) ** 2) - 2.0 * np.real(np.conj(c1) * np.conj(g) * c2)
    den = e * e - np.abs(g) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, num / den, -np.inf)


def _amplitudes(c: np.ndarray, tpl: Template, k1: int, k2: int) -> tuple[complex, complex]:
    e = tpl.energy
    g = complex(_rho(tpl, np.array([k2 - k1]))[0])
    c1, c2 = complex(c[k1]), complex(c[k2])
    den = e * e - abs(g) ** 2
    # G = [[e, conj g], [g, e]]; A = G^-1 c
    return (e * c1 - np.conj(g) * c2) / den, (e * c2 - g * c1) / den


def _rho_signed(tpl: Template, d: np.ndarray) -> np.ndarray:
    """rho at integer lags of any sign (``rho[-d] = conj(rho[d])``)."""
    out = _rho(tpl, np.abs(d))
    return np.where(d >= 0, out, np.conj(out))


def _third(c: np.ndarray, tpl: Template, a1: int, a2: int, q2: float, sigma2: float) -> bool:
    """Model-order check of a resolved pair: does a third echo anywhere within
    ``MAX_SEP`` widths of the pair explain clearly more (the test of :func:`split_peak`
    with ``Q3`` over ``Q2``)? Then the pair is not a reliable model of the peak."""
    n = c.size
    lo_sep, span, step = tpl.grid
    k3 = np.arange(max(1, a1 - span), min(n - 1, a2 + span + 1), step)
    k3 = k3[(np.abs(k3 - a1) >= lo_sep) & (np.abs(k3 - a2) >= lo_sep)]
    if not k3.size:
        return False
    taus = np.stack([np.full(k3.size, a1), np.full(k3.size, a2), k3], axis=1)  # (m, 3)
    g = _rho_signed(tpl, taus[:, :, None] - taus[:, None, :])  # G_ij = rho(tau_i - tau_j)
    b = c[taus]
    try:
        a = np.linalg.solve(g, b[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:
        return False
    q3 = np.real(np.sum(np.conj(b) * a, axis=1))
    gain = float(np.max(q3)) - q2
    return gain > max(K_NOISE * sigma2, K_REL * q2)


def _parabola(ym: float, y0: float, yp: float) -> float:
    den = ym - 2.0 * y0 + yp
    return float(np.clip(0.5 * (ym - yp) / den, -0.5, 0.5)) if den < 0 else 0.0


def noise_power(c: np.ndarray, tpl: Template) -> np.ndarray:
    """Noise power ``sigma^2`` in the units of ``Q`` (white noise: ``E|c|^2 = 2 sigma^2
    rho(0)``), from the median of ``|c|^2`` over the record (last axis; echoes are sparse;
    for a complex Gaussian, ``median |c|^2 = ln 2 E|c|^2``). Shape ``c.shape[:-1]``."""
    med = np.median(np.abs(c) ** 2, axis=-1, overwrite_input=True)  # on a temporary
    return np.asarray(med / (2.0 * math.log(2.0) * tpl.energy))


def split_peak(
    c: np.ndarray,
    tpl: Template,
    index: float,
    *,
    height: float,
    sigma2: float,
    bounds: tuple[float, float] = (-math.inf, math.inf),
) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """Test the echo detected near ``index`` (samples of ``c``) for two merged echoes.

    The peak of ``|c|`` within half a template width of ``index`` is the single-echo
    estimate. Unless a second echo added to it could not gain a ``SCREEN`` fraction of
    the margin below (a cheap pre-screen), the pair ``tau_1 < tau_2`` (``MIN_SEP`` to
    ``MAX_SEP`` widths apart, ``tau_1`` from one width before to half a width after the
    peak) that maximises ``Q2`` replaces it when all of: ``Q2 - Q1 > max(K_NOISE
    sigma^2, K_REL Q1)``; both ``|A_k| >= height``; no third echo would explain clearly
    more again (:func:`_third`).

    ``bounds``: (lo, hi) indices of the neighbouring detections; both components stay more
    than ``MIN_SEP`` widths inside them (a split explains one merged peak, it must not
    re-use a separately detected echo).

    Returns ``((index_1, |A_1|), (index_2, |A_2|))`` (fractional indices, amplitudes in
    reference units), or None (keep the single echo).

    :func:`ogm.extract_echoes` runs the compiled form, :func:`ogm._echo_kernel.split_peaks`,
    on all peaks of a receiver at once; this function is its readable reference (the
    tests compare the two).
    """
    e = tpl.energy
    n = c.size
    w = tpl.width
    lo_sep, hi_sep, step = tpl.grid
    k0 = int(round(index))
    lo, hi = max(0, k0 - w // 2), min(n, k0 + w // 2 + 1)
    if hi <= lo:
        return None
    kp = lo + int(np.argmax(np.abs(c[lo:hi])))
    if kp - w < 1 or kp + w + hi_sep >= n - 1:
        return None
    q1 = float(abs(c[kp]) ** 2) / e
    need = max(K_NOISE * sigma2, K_REL * q1)
    # pre-screen: the gain of a second echo added to the single one at kp (kept fixed),
    # |r|^2 / (E - |rho|^2 / E) with r the single fit's residual; a pair that passes the
    # test below gains at least a good part of this
    d3 = np.arange(kp - w, kp + w + hi_sep + 1) - kp
    d3 = d3[np.abs(d3) >= lo_sep]
    g3 = _rho_signed(tpl, d3)
    r3 = c[kp + d3] - (c[kp] / e) * g3
    add = np.abs(r3) ** 2 / np.maximum(e - np.abs(g3) ** 2 / e, 1e-300)
    if not float(add.max(initial=0.0)) > SCREEN * need:
        return None
    k1 = np.arange(kp - w, kp + w // 2 + 1, step)
    dd = np.arange(lo_sep, hi_sep + 1, step)
    g1 = np.repeat(k1[:, None], dd.size, axis=1)
    g2 = g1 + dd[None, :]
    b_lo, b_hi = bounds[0] + lo_sep, bounds[1] - lo_sep
    inside = (g1 > b_lo) & (g2 < b_hi)
    if not inside.any():
        return None
    q = np.where(inside, _q2(c, tpl, g1, g2), -np.inf)
    i, j = np.unravel_index(int(np.argmax(q)), q.shape)
    a1, a2 = int(g1[i, j]), int(g2[i, j])
    # refine on the sample grid
    h1, h2 = np.meshgrid(
        np.arange(a1 - step, a1 + step + 1), np.arange(a2 - step, a2 + step + 1), indexing="ij"
    )
    ok = (h2 - h1 >= lo_sep) & (h1 >= 1) & (h2 < n - 1) & (h1 > b_lo) & (h2 < b_hi)
    qf = np.where(ok, _q2(c, tpl, np.clip(h1, 0, n - 1), np.clip(h2, 0, n - 1)), -np.inf)
    i, j = np.unravel_index(int(np.argmax(qf)), qf.shape)
    a1, a2 = int(h1[i, j]), int(h2[i, j])
    q2 = float(qf[i, j])
    if not q2 - q1 > need:
        return None
    A1, A2 = _amplitudes(c, tpl, a1, a2)
    if not (abs(A1) >= height and abs(A2) >= height):
        return None
    if _third(c, tpl, a1, a2, q2, sigma2):
        return None
    three = np.array([-1, 0, 1])
    d1 = _parabola(*(float(v) for v in _q2(c, tpl, a1 + three, np.full(3, a2))))
    d2 = _parabola(*(float(v) for v in _q2(c, tpl, np.full(3, a1), a2 + three)))
    return (a1 + d1, float(abs(A1))), (a2 + d2, float(abs(A2)))
