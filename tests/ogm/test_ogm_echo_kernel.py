"""The compiled steps of echo extraction (ogm._echo_kernel) against independent truth.

- the band-pass against ``scipy.signal.sosfiltfilt`` itself;
- the analytic correlation against a brute-force correlation sum and
  ``scipy.signal.hilbert`` of it on the padded length;
- the batched two-echo fit against the per-peak :func:`ogm.matched.split_peak` and the
  delays of signals built in closed form (tests/ogm/test_ogm_matched.py's signals);
- the fused per-block chain against the separate steps, and thread-count independence.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
import synth
from scipy import fft as sfft
from scipy.signal import butter, find_peaks, hilbert, sosfiltfilt
from test_ogm_matched import FS, N, _c, _echoes, _template

import ogm
from ogm._echo_kernel import split_peaks
from ogm.echoes import _envelope_noise, _process_chunk, bandpass
from ogm.matched import K_NOISE, K_REL, SCREEN, analytic_xcorr, noise_power, split_peak


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("n_t", [28, 29, 500, 4001])
def test_bandpass_is_scipy_sosfiltfilt(dtype, n_t):
    rng = np.random.default_rng(n_t)
    x = rng.standard_normal((3, 2, n_t)).astype(dtype) + dtype(0.3)  # an offset too
    p = ogm.MappingParams()
    sos = butter(p.filter_order, [p.band_low, p.band_high], "bandpass", fs=FS, output="sos")
    want = sosfiltfilt(sos, np.asarray(x, dtype=np.float64), axis=-1)
    got = bandpass(x, FS, p)
    assert got.dtype == np.float64 and got.shape == x.shape
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_bandpass_leaves_records_shorter_than_the_padding():
    x = np.arange(27, dtype=np.float32)
    np.testing.assert_array_equal(bandpass(x, FS, ogm.MappingParams()), x.astype(np.float64))


@pytest.mark.parametrize("shift", [0, 37, -11])
def test_analytic_xcorr_is_the_hilbert_pair_of_the_brute_force_correlation(shift):
    rng = np.random.default_rng(5)
    n_t, m = 300, 25
    x = rng.standard_normal((2, n_t))
    w = rng.standard_normal(m)
    (c,) = analytic_xcorr(x, [w], [shift])
    n = sfft.next_fast_len(n_t + m + abs(shift), real=False)
    for r in range(2):
        # brute-force circular correlation on the padded length, lag j - shift at index j
        xp = np.zeros(n)
        xp[:n_t] = x[r]
        full = np.array([sum(xp[(k + i) % n] * w[i] for i in range(m)) for k in range(n)])
        want = np.asarray(hilbert(full))[(np.arange(n_t) - shift) % n]
        np.testing.assert_allclose(c[r], want, rtol=0, atol=1e-11)


def _cases():
    """Closed-form records: (x, true first delays of the pairs): a merged pair and an
    isolated echo, a three-echo cluster beside an isolated echo, two isolated echoes."""
    tpl = _template()
    w = tpl.width / FS
    rng = np.random.default_rng(11)
    out = []
    for phase in (0.0, 1.3, np.pi):
        taus = [400e-6, 400e-6 + 0.7 * w, 900e-6]
        amps = [0.8, 0.5 * np.exp(1j * phase), 0.5]
        out.append((_echoes(taus, amps) + 0.004 * rng.standard_normal(N), [400e-6]))
    x = _echoes([300e-6, 650e-6, 650e-6 + 0.75 * w, 650e-6 + 1.5 * w], [0.6, 0.7, 0.6, 0.7])
    out.append((x + 0.004 * rng.standard_normal(N), []))
    out.append((_echoes([500e-6, 900e-6], [0.6, 0.3]) + 0.01 * rng.standard_normal(N), []))
    return tpl, out


def test_batched_split_matches_the_per_peak_fit_and_the_closed_form_delays():
    tpl, cases = _cases()
    lo_sep, hi_sep, step = tpl.grid
    n_split = 0
    for x, first in cases:
        c = _c(x, tpl)
        s2 = float(noise_power(c, tpl))
        k, _ = find_peaks(np.abs(c) / tpl.energy, height=0.1, distance=tpl.width // 2)
        idx = k.astype(np.float64) + 0.25  # fractional, as the refined peaks are
        split, res = split_peaks(
            c, tpl.rho, tpl.width, lo_sep, hi_sep, step, idx, 0.1, s2, K_NOISE, K_REL, SCREEN
        )
        for i in range(idx.size):
            bounds = (
                float(idx[i - 1]) if i > 0 else -math.inf,
                float(idx[i + 1]) if i + 1 < idx.size else math.inf,
            )
            pair = split_peak(c, tpl, float(idx[i]), height=0.1, sigma2=s2, bounds=bounds)
            assert (pair is not None) == bool(split[i]), (i, pair, res[i])
            if pair is not None:
                np.testing.assert_allclose(
                    res[i], [pair[0][0], pair[0][1], pair[1][0], pair[1][1]], rtol=0, atol=1e-8
                )
        got = sorted(float(tpl.arrival(r[0], 0.0, FS)) for r in res[split])
        assert len(got) == len(first)
        for t, tau in zip(got, first, strict=True):
            assert abs(t - tau) <= 0.05e-6
        n_split += int(split.sum())
    assert n_split == 3  # the pair of each of the three pair records


def test_batched_split_of_no_peaks():
    tpl = _template()
    lo_sep, hi_sep, step = tpl.grid
    c = _c(_echoes([500e-6], [0.5]), tpl)
    split, res = split_peaks(
        c, tpl.rho, tpl.width, lo_sep, hi_sep, step, np.zeros(0), 0.1, 1e-3, 30.0, 0.02, 0.25
    )
    assert split.shape == (0,) and res.shape == (0, 4)


@pytest.mark.parametrize("with_template", [True, False])
def test_block_chain_equals_the_separate_steps(with_template):
    tpl = _template() if with_template else None
    rng = np.random.default_rng(3)
    chunk = rng.standard_normal((2, 3, 2, 4000)).astype(np.float32)
    exc = synth.excitation()
    p = ogm.MappingParams()
    env, zr, mf = _process_chunk(chunk, exc, FS, p, tpl)
    xbp = bandpass(chunk, FS, p)
    # one padded length for both correlations, as extract_echoes always had
    ws, shifts = ([exc, tpl.wave], [0, tpl.shift(FS)]) if tpl else ([exc], [0])
    z = analytic_xcorr(xbp, ws, shifts)[0]
    env0, _ = _envelope_noise(z)
    np.testing.assert_allclose(env, env0, rtol=0, atol=1e-12 * env0.max())
    np.testing.assert_allclose(zr, z.real, rtol=0, atol=1e-12 * env0.max())
    if tpl is None:
        assert mf is None
        return
    _, c0 = analytic_xcorr(xbp, [exc, tpl.wave], [0, tpl.shift(FS)])
    np.testing.assert_allclose(mf, c0, rtol=0, atol=1e-12 * np.abs(c0).max())


def test_echo_table_does_not_depend_on_threads_or_their_timing(tmp_path, monkeypatch):
    """The echo table is the same with one numba thread, and with three prefetching
    worker threads of which the first submitted job starts last (so the jobs reach the
    file out of their order): job k must still read block k and its result be used
    k-th. 40 poses = 3 blocks of 16 and a short one past them, so the end of the file is
    covered too. (Before the fix the second job read block 0 here and the table came out
    of pose order.)"""
    import time
    from concurrent.futures import ThreadPoolExecutor

    import ogm.echoes as echoes

    rng = np.random.default_rng(8)
    poses = np.column_stack([rng.uniform(0.2, 1.0, 40), rng.uniform(0.2, 0.8, 40), np.zeros(40)])
    path = synth.write_dataset(tmp_path / "r.h5", poses, noise=0.01, seed=2)
    ds = ogm.read_dataset(path)
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = ogm.extract_echoes(ds).columns()
    finally:
        numba.set_num_threads(threads)

    class FirstJobLate(ThreadPoolExecutor):
        submitted = 0

        def submit(self, fn, /, *args, **kwargs):  # type: ignore[no-untyped-def]
            FirstJobLate.submitted += 1
            if FirstJobLate.submitted == 1:

                def late(*a, **k):  # type: ignore[no-untyped-def]
                    time.sleep(0.2)
                    return fn(*a, **k)

                return super().submit(late, *args, **kwargs)
            return super().submit(fn, *args, **kwargs)

    monkeypatch.setattr(echoes, "PREFETCH", 3)
    monkeypatch.setattr(echoes, "ThreadPoolExecutor", FirstJobLate)
    many = ogm.extract_echoes(ds).columns()
    assert FirstJobLate.submitted >= 4
    assert len(one["range"]) > 0 and len(np.unique(one["pose"])) > 30
    for k, v in one.items():
        np.testing.assert_array_equal(v, many[k], err_msg=k)
