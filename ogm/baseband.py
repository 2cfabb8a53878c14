"""Echo extraction at a complex baseband: one FFT per A-scan (docs/mapping.md, "Echo
extraction at baseband").

The band-pass, the correlation with the excitation, the matched filter with the reference
echo and the analytic signal are all products in the frequency domain. Per A-scan one real
FFT (zero-padded to ``n`` samples, beyond the longest correlation, so nothing wraps) gives
the spectrum ``X``; the kept band ``k_lo .. k_lo + K - 1`` of bins (where the filters pass
more than ``BAND_EPS`` of their peak) is multiplied by

- ``2 |H(f)|^2 conj(E(f))``: the zero-phase band-pass (the response of
  ``scipy.signal.sosfiltfilt`` with the Butterworth band-pass of ``scipy.signal.butter``,
  :func:`butterworth_power`), the correlation with the excitation ``E`` and the analytic
  signal (negative frequencies dropped, positive ones doubled);
- ``2 |H(f)|^2 conj(W(f)) exp(-2 pi i f shift / fs)``: the same with the matched filter's
  template ``W`` placed at lag ``-shift`` (:meth:`ogm.matched.Template.shift`);

and only those bins are transformed back, by an inverse FFT of ``M = n / D`` points: the
complex baseband ``q[m]``, the analytic signal demodulated by the band's centre bin ``k_c``
and sampled every ``D``-th sample,

    z(j) = exp(2 pi i k_c j / n) q(j / D),

exactly at ``j = D m`` and, between, by a Kaiser-windowed sinc of ``2 L`` taps
(:attr:`BasebandPlan.taps`; the band fills less than ``1 / OVERSAMPLE`` of the baseband
rate, so the interpolation error is below ``10^(-INTERP_DB / 20)`` of the signal). The
envelope is ``|z(j)| = |q(j / D)|``. Peaks are searched on the baseband envelope and
refined on full-rate samples (:mod:`ogm._baseband_kernel`).

What differs from the full-rate reference (:func:`ogm.echoes.extract_echoes` with
``exact=True``): the band-pass is applied in the frequency domain instead of by the
recursive filter with odd padding (the two differ within a filter's ring-down, about
0.1 ms, of the record's ends), the bins outside the kept band are dropped, and the noise
medians are taken over the baseband samples instead of every sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import MappingInputError

__all__ = [
    "BAND_EPS",
    "INTERP_DB",
    "OVERSAMPLE",
    "BasebandPlan",
    "analytic_band",
    "bandpass_fft",
    "fast_len",
    "butterworth_power",
    "make_plan",
    "padded",
]

#: Bins kept: where ``|H|^2 |E|`` (or ``|H|^2 |W|``) is at least this fraction of its peak.
BAND_EPS = 1e-7
#: The baseband rate is at least this many times the kept band's width.
OVERSAMPLE = 2.4
#: Stop-band attenuation of the interpolation kernel, dB.
INTERP_DB = 120.0


def butterworth_power(
    f: np.ndarray, band_low: float, band_high: float, order: int, fs: float
) -> np.ndarray:
    """``|H(f)|^2`` of the digital Butterworth band-pass ``scipy.signal.butter(order,
    [band_low, band_high], "bandpass", fs=fs)``: the response of its zero-phase
    ``sosfiltfilt``. Closed form of the bilinear design: with the pre-warped frequency
    ``w = 2 fs tan(pi f / fs)`` (rad/s), ``w0^2 = w_low w_high`` and ``bw = w_high -
    w_low``, ``|H|^2 = 1 / (1 + ((w^2 - w0^2) / (w bw))^(2 order))``. ``f`` in Hz, in
    ``[0, fs / 2]``."""
    f = np.asarray(f, dtype=np.float64)

    def warp(v: np.ndarray | float) -> np.ndarray:
        return np.asarray(2.0 * fs * np.tan(np.pi * np.asarray(v) / fs))

    w1, w2, w = warp(band_low), warp(band_high), warp(np.minimum(f, 0.5 * fs * (1 - 1e-12)))
    with np.errstate(divide="ignore", invalid="ignore"):
        v = (w * w - w1 * w2) / (w * (w2 - w1))
        out = 1.0 / (1.0 + v ** (2 * order))
    return np.where(w > 0, out, 0.0)


def _check_band(fs: float, band_high: float) -> None:
    nyq = 0.5 * fs
    if band_high >= nyq:
        raise MappingInputError(
            f"mapping parameter 'band_high' = {band_high} Hz is not below the Nyquist "
            f"frequency {nyq} Hz"
        )


def padded(x: np.ndarray, order: int) -> tuple[np.ndarray, int]:
    """Records (last axis time) as ``scipy.signal.sosfiltfilt`` starts them, for a
    filter in the frequency domain: odd extension by its ``padlen`` (``3 (2 order + 1)``
    samples) at both ends, less the first extended value ``c0`` (its forward pass starts
    in the steady state of a constant ``c0``, to which a band-pass answers nothing) times
    a raised-cosine ramp from 1 to 0 over the record (so slow that the band-pass passes
    none of it, 1e-9). The start of the zero-phase filtered result is then
    ``sosfiltfilt``'s (1e-7 of the peak in the first 0.05 ms, against 0.3 with zero
    padding); the end stays within 2e-3. Returns the padded records and ``padlen``."""
    x = np.asarray(x, dtype=np.float64)
    n_t = x.shape[-1]
    pad = min(3 * (2 * order + 1), n_t - 2)
    if pad < 1:
        return x.copy(), 0
    head = 2.0 * x[..., :1] - x[..., pad:0:-1]
    tail = 2.0 * x[..., -1:] - x[..., -2 : -pad - 2 : -1]
    ext = np.concatenate([head, x, tail], axis=-1)
    size = ext.shape[-1]
    a = min(1500, size // 8)
    u = np.clip((np.arange(size) - a) / max(size - 2 * a, 1), 0.0, 1.0)
    ext -= ext[..., :1] * (0.5 * (1.0 + np.cos(np.pi * u)))
    return ext, pad


def bandpass_fft(
    a: np.ndarray, fs: float, band_low: float, band_high: float, order: int
) -> np.ndarray:
    """Zero-phase band-pass of A-scans (last axis time) in the frequency domain: the
    spectrum of the record zero-padded to twice its length times
    :func:`butterworth_power`; float64. The response of ``scipy.signal.sosfiltfilt``
    (:func:`ogm.echoes.bandpass`) away from the record's ends."""
    _check_band(fs, band_high)
    n_t = np.asarray(a).shape[-1]
    x, pad = padded(a, order)
    n = fast_len(2 * x.shape[-1])
    spec = np.fft.rfft(x, n, axis=-1)
    spec *= butterworth_power(np.fft.rfftfreq(n, 1.0 / fs), band_low, band_high, order, fs)
    return np.fft.irfft(spec, n, axis=-1)[..., pad : pad + n_t]


def fast_len(n: int, primes: tuple[int, ...] = (2, 3, 5)) -> int:
    """Smallest integer >= n with no prime factor outside ``primes`` (a fast FFT length;
    ``(2, 3, 5, 7, 11)`` is ``scipy.fft.nextfast_len(n, real=False)``)."""
    v = max(1, int(n))
    while True:
        r = v
        for p in primes:
            while r % p == 0:
                r //= p
        if r == 1:
            return v
        v += 1


@dataclass(frozen=True)
class BasebandPlan:
    """The transform of :mod:`ogm.baseband` for records of one length.

    Attributes
    ----------
    n_t : int
        Samples per record.
    fs : float
        Hz, the full sample rate.
    n : int
        Samples of the zero-padded FFT, ``decimation * m``.
    m : int
        Baseband samples (the inverse FFT's length).
    decimation : int
        ``D``: full-rate samples per baseband sample.
    k_lo, n_bins : int
        First kept rFFT bin and the number kept, ``K``.
    k_c : int
        The centre bin that the baseband is demodulated by (``k_lo + K // 2``).
    weight_exc : (K,) complex128
        The excitation correlation's weights of the kept bins, scaled by ``m / n``.
    weight_mf : (K,) complex128 or None
        The matched filter's, None without a template.
    taps : (D, 2 L) float64
        Interpolation kernel: ``q(m0 + r / D) = sum_t taps[r, t] q[m0 - L + 1 + t]``.
    phase : (n,) complex128
        ``exp(2 pi i k_c j / n)``, j = 0 .. n - 1.
    order : int
        The band-pass's Butterworth order (the records' padding, :func:`padded`).
    """

    n_t: int
    fs: float
    n: int
    m: int
    decimation: int
    k_lo: int
    n_bins: int
    k_c: int
    weight_exc: np.ndarray
    weight_mf: np.ndarray | None
    taps: np.ndarray
    phase: np.ndarray
    order: int = 4

    @property
    def half_taps(self) -> int:
        return int(self.taps.shape[1] // 2)


def _kaiser_taps(decimation: int, fp: float) -> np.ndarray:
    """Polyphase Kaiser-windowed sinc (cut-off half the baseband rate) for a signal whose
    spectrum lies within ``|f| <= fp`` cycles per baseband sample: ``INTERP_DB`` of
    stop-band attenuation over the transition ``fp .. 1 - fp`` (Kaiser's formulas)."""
    width = max(1.0 - 2.0 * fp, 0.05)
    a = INTERP_DB
    n_taps = int(math.ceil((a - 7.95) / (14.36 * width))) + 1
    half = max(2, (n_taps + 1) // 2)
    beta = 0.1102 * (a - 8.7)
    t = np.arange(-half + 1, half + 1, dtype=np.float64)  # tap offsets from m0
    r = np.arange(decimation, dtype=np.float64)[:, None] / decimation
    x = r - t[None, :]  # distance of the evaluation point from each tap, baseband samples
    win = np.i0(beta * np.sqrt(np.clip(1.0 - (x / half) ** 2, 0.0, None))) / np.i0(beta)
    taps = np.sinc(x) * win
    taps[0] = 0.0
    taps[0, half - 1] = 1.0  # on a baseband sample: the sample itself
    return taps


def make_plan(
    n_t: int,
    fs: float,
    excitation: np.ndarray,
    band: tuple[float, float, int],
    template: tuple[np.ndarray, int] | None = None,
) -> BasebandPlan:
    """The baseband transform of records of ``n_t`` samples at ``fs`` Hz.

    ``band``: (band_low Hz, band_high Hz, Butterworth order); ``template``: the matched
    filter's (wave, shift in samples), or None.
    """
    band_low, band_high, order = band
    _check_band(fs, band_high)
    ex = np.asarray(excitation, dtype=np.float64)
    longest = ex.size if template is None else max(ex.size, template[0].size)
    shift = 0 if template is None else int(template[1])
    pad = max(0, min(3 * (2 * order + 1), n_t - 2))  # the start of :func:`padded`
    need = n_t + 2 * pad + longest + abs(shift)
    # the kept band, from the filters' magnitudes on a grid of the needed length
    n0 = fast_len(need)
    f0 = np.fft.rfftfreq(n0, 1.0 / fs)
    h2 = butterworth_power(f0, band_low, band_high, order, fs)
    mags = [h2 * np.abs(np.fft.rfft(ex, n0))]
    if template is not None:
        mags.append(h2 * np.abs(np.fft.rfft(template[0], n0)))
    keep = np.zeros(f0.size, dtype=bool)
    for mag in mags:
        keep |= mag >= BAND_EPS * mag.max()
    keep[0] = keep[-1] = False  # DC and Nyquist: not in a band-pass
    idx = np.flatnonzero(keep)
    if not idx.size:
        raise MappingInputError("the band-pass and the excitation share no frequencies")
    f_lo, f_hi = float(f0[idx[0]]), float(f0[idx[-1]])
    width = max(f_hi - f_lo, fs / n0)
    # the padded length of the full-rate reference (its analytic signal depends on it),
    # decimated by its largest divisor that keeps the band within 1 / OVERSAMPLE
    n = fast_len(need, (2, 3, 5, 7, 11))
    d_max = max(1, int(fs / (OVERSAMPLE * width)))
    decimation = max(v for v in range(1, d_max + 1) if n % v == 0)
    m = n // decimation
    df = fs / n
    k_lo = max(1, int(math.floor(f_lo / df)) - 1)
    k_hi = min(n // 2 - 1 if n % 2 == 0 else n // 2, int(math.ceil(f_hi / df)) + 1)
    n_bins = k_hi - k_lo + 1
    if n_bins > m:  # only with a band wider than the oversampling allows (tiny records)
        decimation, m = 1, n
        k_lo, n_bins = 1, (n - 1) // 2
    k = np.arange(k_lo, k_lo + n_bins)
    f = k * (fs / n)
    h2 = butterworth_power(f, band_low, band_high, order, fs)
    scale = m / n
    # the records enter padded by ``pad`` samples (:func:`padded`): index j + pad of the
    # padded record is sample j
    scale_k = scale * np.exp(2j * np.pi * ((k * pad) % n) / n)
    spec_e = np.fft.rfft(ex, n)[k]
    weight_exc = 2.0 * scale_k * h2 * np.conj(spec_e)
    weight_mf = None
    if template is not None:
        spec_w = np.fft.rfft(np.asarray(template[0], dtype=np.float64), n)[k]
        rot = np.exp(-2j * np.pi * ((k * shift) % n) / n)  # the template at lag -shift
        weight_mf = 2.0 * scale_k * h2 * np.conj(spec_w) * rot
    kc = n_bins // 2
    fp = max(kc, n_bins - 1 - kc) / m
    j = np.arange(n, dtype=np.int64)
    phase = np.exp(2j * np.pi * (((k_lo + kc) * j) % n) / n)
    return BasebandPlan(
        n_t=int(n_t), fs=float(fs), n=int(n), m=int(m), decimation=int(decimation),
        k_lo=int(k_lo), n_bins=int(n_bins), k_c=int(k_lo + kc), order=int(order),
        weight_exc=weight_exc, weight_mf=weight_mf, taps=_kaiser_taps(decimation, fp),
        phase=phase,
    )  # fmt: skip


def analytic_band(plan: BasebandPlan, x: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Baseband of the excitation correlation and of the matched filter of records ``x``
    (rows, ``plan.n_t``): (rows, ``plan.m``) complex128 each (the second None without a
    template): one real FFT per row, the kept bins weighted, one short inverse FFT each."""
    rows, _ = padded(np.asarray(x).reshape(-1, plan.n_t), plan.order)
    spec = np.fft.rfft(rows, plan.n, axis=-1)[:, plan.k_lo : plan.k_lo + plan.n_bins]
    kc = plan.k_c - plan.k_lo
    out: list[np.ndarray | None] = []
    for w in (plan.weight_exc, plan.weight_mf):
        if w is None:
            out.append(None)
            continue
        y = np.zeros((rows.shape[0], plan.m), dtype=np.complex128)
        # bin k_lo + kappa at index (kappa - kc) mod m: the baseband demodulated by k_c
        y[:, : plan.n_bins - kc] = spec[:, kc:] * w[kc:]
        y[:, plan.m - kc :] = spec[:, :kc] * w[:kc]
        out.append(np.fft.ifft(y, axis=-1))  # w holds m / n: (1 / n) sum over the bins
    assert out[0] is not None
    return out[0], out[1]
