"""The two-echo fit of merged peaks (ogm.matched) against signals built in closed form.

Truth: the A-scans are sums of copies of a known pulse at delays and complex amplitudes
chosen here (a phase rotation is ``cos(phi) s - sin(phi) H[s]``, H the Hilbert transform),
so the delays the fit must return are known exactly; correlations are checked against a
brute-force sum.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import find_peaks, hilbert

from ogm.matched import analytic_xcorr, make_template, noise_power, split_peak

FS = 10e6  # Hz
F0 = 145e3  # Hz
CYCLES = 4
T_REF = 200e-6  # s, arrival of the reference echo in its own record
N = 12000  # samples of the test A-scans (1.2 ms)


def _pulse_analytic(t: np.ndarray) -> np.ndarray:
    """Analytic signal of a 4-cycle Hann burst at F0 starting at t = 0 (by FFT on a long,
    zero-padded support, so the Hilbert part is accurate)."""
    dur = CYCLES / F0
    w = np.where((t >= 0) & (t <= dur), 0.5 - 0.5 * np.cos(2 * np.pi * t / dur), 0.0)
    return np.asarray(hilbert(w * np.sin(2 * np.pi * F0 * t)))


def _echoes(delays: list[float], amps: list[complex], n: int = N) -> np.ndarray:
    """sum_k Re(A_k s_a(t - tau_k)) on n samples from t = 0, s_a via one padded FFT."""
    t = np.arange(n) / FS
    out = np.zeros(n)
    for tau, a in zip(delays, amps, strict=True):
        out += np.real(a * _pulse_analytic(t - tau))
    return out


def _template():  # the reference echo: amplitude 1 at T_REF
    ref = _echoes([T_REF], [1.0], n=4000)
    return make_template(ref, T_REF)


def _c(x: np.ndarray, tpl) -> np.ndarray:
    (c,) = analytic_xcorr(x, [tpl.wave], [tpl.shift(FS)])
    return c


def test_analytic_xcorr_real_part_is_the_brute_force_correlation():
    rng = np.random.default_rng(1)
    x = rng.standard_normal((2, 600))
    w = rng.standard_normal(40)
    for shift in (0, 9, 250, -7):
        (c,) = analytic_xcorr(x, [w], [shift])
        brute = np.array(
            [
                [sum(x[r, j - shift + m] * w[m] for m in range(40) if 0 <= j - shift + m < 600)
                 for j in range(600)]
                for r in range(2)
            ]
        )  # fmt: skip
        assert c.shape == x.shape
        np.testing.assert_allclose(c.real, brute, atol=1e-12)


def test_template_times_an_isolated_echo_exactly():
    tpl = _template()
    tau = 531.37e-6
    c = _c(_echoes([tau], [0.5]), tpl)
    k = int(np.argmax(np.abs(c)))
    assert abs(float(tpl.arrival(k, 0.0, FS)) - tau) <= 0.5 / FS
    assert abs(np.abs(c[k]) / tpl.energy - 0.5) < 0.01  # amplitude in reference units


@pytest.mark.parametrize("phase", [0.0, 1.3, np.pi])
def test_merged_pair_is_split_at_the_true_delays(phase):
    """Two echoes 0.7 template widths apart (one merged envelope peak, biased toward the
    second): the fit returns the first delay within 0.05 us and its amplitude within 3 %."""
    tpl = _template()
    sep = 0.7 * tpl.width / FS
    tau1, tau2 = 600.21e-6, 600.21e-6 + sep
    a1, a2 = 0.8, 0.5 * np.exp(1j * phase)
    rng = np.random.default_rng(7)
    x = _echoes([tau1, tau2], [a1, a2]) + 0.004 * rng.standard_normal(N)  # ~40 dB SNR
    c = _c(x, tpl)
    env = np.abs(c) / tpl.energy
    peaks, _ = find_peaks(env, height=0.1)
    assert len(peaks) == 1  # the two echoes are not separate peaks
    k = int(peaks[0])
    single = float(tpl.arrival(k, 0.0, FS))
    pair = split_peak(c, tpl, k, height=0.1, sigma2=noise_power(c, tpl))
    assert pair is not None
    (i1, amp1), (i2, amp2) = pair
    t1, t2 = float(tpl.arrival(i1, 0.0, FS)), float(tpl.arrival(i2, 0.0, FS))
    assert abs(t1 - tau1) <= 0.05e-6
    assert abs(t2 - tau2) <= 0.2e-6
    assert abs(amp1 - a1) <= 0.03 * a1
    assert abs(amp2 - abs(a2)) <= 0.05
    # the merged peak alone was off by more than the fit's error
    assert abs(single - tau1) > 10 * abs(t1 - tau1)


def test_isolated_echo_in_noise_is_not_split():
    tpl = _template()
    for seed in range(10):
        rng = np.random.default_rng(seed)
        x = _echoes([700e-6], [0.6]) + 0.01 * rng.standard_normal(N)
        c = _c(x, tpl)
        k = int(np.argmax(np.abs(c)))
        assert split_peak(c, tpl, k, height=0.1, sigma2=noise_power(c, tpl)) is None


def test_three_merged_echoes_are_left_alone():
    """A cluster of three echoes is not a pair: the model-order check rejects the split
    (the single-peak estimate is kept rather than a wrong pair)."""
    tpl = _template()
    w = tpl.width / FS
    x = _echoes([650e-6, 650e-6 + 0.75 * w, 650e-6 + 1.5 * w], [0.7, 0.6, 0.7])
    c = _c(x, tpl)
    k = int(np.argmax(np.abs(c)))
    assert split_peak(c, tpl, k, height=0.1, sigma2=noise_power(c, tpl)) is None
