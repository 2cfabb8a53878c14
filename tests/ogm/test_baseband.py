"""Echo extraction at a complex baseband (ogm.baseband, ogm._baseband_kernel) against the
full-rate reference (``extract_echoes(..., exact=True)``, the extraction as it was before
the baseband path, kept as the reference implementation).

Outside truths: ``scipy.signal`` (the Butterworth design's response, ``sosfreqz``; the
zero-phase filter, ``sosfiltfilt``), the full-rate reference path on every sample, and the
stored echo table of ``tests/data/cone-fixture-map.npz`` (made at commit e59f4ea, see
tests/ogm/test_cone_fixture.py). Tolerances are the issue's: ranges within 0.05 mm,
amplitudes within 0.1 dB, the same echoes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ogm
from ogm import MappingParams
from ogm.baseband import analytic_band, bandpass_fft, butterworth_power, make_plan
from ogm.echoes import EchoExtractor, _process_chunk, _setup, extract_echoes, find_peaks_refined

DATA = Path(__file__).resolve().parents[1] / "data"
DATASET = DATA / "cone-fixture-s0.h5"
MAP = DATA / "cone-fixture-map.npz"
RANGE_TOL = 0.05e-3  # m
AMP_TOL_DB = 0.1


@pytest.fixture(scope="module")
def ds() -> ogm.Dataset:
    return ogm.read_dataset(DATASET)


@pytest.mark.parametrize("order", [2, 4])
def test_butterworth_power_is_scipys_design(order: int) -> None:
    signal = pytest.importorskip("scipy.signal")
    fs = 10e6
    sos = signal.butter(order, [50e3, 200e3], "bandpass", fs=fs, output="sos")
    f = np.linspace(1e3, 2e6, 3000)
    _, h = signal.sosfreqz(sos, worN=f, fs=fs)
    np.testing.assert_allclose(butterworth_power(f, 50e3, 200e3, order, fs), np.abs(h) ** 2,
                               rtol=1e-9, atol=1e-14)  # fmt: skip


def test_bandpass_fft_is_sosfiltfilt_away_from_the_ends(ds: ogm.Dataset) -> None:
    signal = pytest.importorskip("scipy.signal")
    p = MappingParams.from_dataset(ds).resolved(ds)
    x = np.asarray(ds.ascan[0:1], dtype=np.float64)[0, 0, 0]
    sos = signal.butter(p.filter_order, [p.band_low, p.band_high], "bandpass",
                        fs=ds.sample_rate, output="sos")  # fmt: skip
    want = signal.sosfiltfilt(sos, x)
    got = bandpass_fft(x, ds.sample_rate, p.band_low, p.band_high, p.filter_order)
    inner = slice(2000, x.size - 2000)  # 0.2 ms from the ends: the filters' start-up differs
    assert np.max(np.abs(got[inner] - want[inner])) < 1e-8 * np.max(np.abs(want))


def test_the_baseband_is_the_full_rate_analytic_correlation(ds: ogm.Dataset) -> None:
    p = MappingParams.from_dataset(ds).resolved(ds)
    s = _setup(ds, p)
    blk = np.asarray(ds.ascan[0:1])
    env, _, mf = _process_chunk(blk, ds.excitation, ds.sample_rate, p, s.template)
    assert s.template is not None and mf is not None
    n_t = blk.shape[-1]
    plan = make_plan(n_t, ds.sample_rate, ds.excitation, (p.band_low, p.band_high, p.filter_order),
                     (s.template.wave, s.template.shift(ds.sample_rate)))  # fmt: skip
    exc, qm = analytic_band(plan, blk.reshape(-1, n_t))
    assert qm is not None and plan.decimation > 4
    d = plan.decimation
    rows_env, rows_mf = env.reshape(-1, n_t), mf.reshape(-1, n_t)
    inner = np.arange(1500 // d, (n_t - 1500) // d)  # samples on the baseband grid
    scale = np.abs(rows_env).max()
    assert np.max(np.abs(np.abs(exc[:, inner]) - rows_env[:, inner * d])) < 1e-4 * scale
    # between the baseband samples: the interpolated full-rate matched filter
    taps, half = plan.taps, plan.half_taps
    js = np.arange(2400, 2500)
    for row in range(qm.shape[0]):
        got = []
        for j in js:
            m0, r = divmod(int(j), d)
            idx = (m0 - half + 1 + np.arange(2 * half)) % plan.m
            got.append(plan.phase[j] * np.dot(taps[r], qm[row, idx]))
        err = np.abs(np.asarray(got) - rows_mf[row, js])
        assert err.max() < 1e-4 * np.abs(rows_mf[row]).max()


def _assert_same_echoes(a: ogm.EchoTable, b: ogm.EchoTable) -> None:
    assert len(a) == len(b)
    for col in ("pose", "arrangement", "direction"):
        np.testing.assert_array_equal(getattr(a, col), getattr(b, col))
    assert np.max(np.abs(a.range - b.range), initial=0.0) <= RANGE_TOL
    db = np.abs(20 * np.log10(b.amplitude / a.amplitude))
    assert np.max(db, initial=0.0) <= AMP_TOL_DB


@pytest.mark.parametrize("model", ["wall", "cone"])
def test_baseband_echoes_of_the_recorded_fixture_are_the_references(
    ds: ogm.Dataset, model: str
) -> None:
    p = MappingParams.from_dataset(ds, model=model)
    exact = extract_echoes(ds, p, exact=True)
    fast = extract_echoes(ds, p)
    assert len(fast) > 20
    _assert_same_echoes(exact, fast)


def test_baseband_echoes_are_the_stored_echo_table() -> None:
    ds = ogm.read_dataset(DATASET)
    with np.load(MAP) as z:
        x0, y0, x1, y1 = (float(v) for v in z["extent"])
        stored = ogm.EchoTable(
            **{
                c: z[f"echo_{c}"]
                for c in (
                    "pose",
                    "arrangement",
                    "direction",
                    "range",
                    "amplitude",
                    "t1",
                    "t2",
                    "snr_db",
                    "x",
                    "y",
                    "theta",
                )
            }  # fmt: skip
        )
    p = MappingParams.from_dataset(ds, extent=(x0, y0, x1, y1), model="cone")
    _assert_same_echoes(stored, extract_echoes(ds, p))


def test_the_extractor_streams_pose_by_pose_to_the_same_table(ds: ogm.Dataset) -> None:
    p = MappingParams.from_dataset(ds)
    whole = extract_echoes(ds, p)
    ex = EchoExtractor(ds, p)
    a = np.asarray(ds.ascan[0 : ds.ascan.shape[0]])
    parts = [ex.extract(a[k : k + 1], first_pose=k) for k in range(a.shape[0])]
    for col in whole.columns():
        got = np.concatenate([getattr(t, col) for t in parts])
        np.testing.assert_array_equal(got, getattr(whole, col), err_msg=col)
    # the believed poses given by the caller place the echoes
    moved = ds.pose[2:3] + np.array([[0.1, 0.0, 0.0]])
    t = ex.extract(a[2:3], first_pose=2, poses=moved)
    ref = parts[2]
    np.testing.assert_allclose(t.x, ref.x + 0.1, atol=1e-12)
    np.testing.assert_array_equal(t.range, ref.range)


def test_bad_block_shape_is_refused(ds: ogm.Dataset) -> None:
    ex = EchoExtractor(ds)
    with pytest.raises(ogm.MappingInputError, match="shape"):
        ex.transform(np.zeros((1, 3, 2, 10), dtype=np.float32))


@pytest.fixture(scope="module")
def fea(tmp_path_factory: pytest.TempPathFactory) -> ogm.Dataset:
    """paper-fea-plate-v1 with a 0.2 m step (19 poses x 3 arrangements, 2 ms records)."""
    import scenarios
    from gwsim import simulate_dataset

    path = tmp_path_factory.mktemp("fea") / "fea.h5"
    sc = scenarios.load("paper-fea-plate-v1", overrides={"robot.step": 0.2})
    simulate_dataset(sc, path, seed=3, workers=1, progress=False)
    return ogm.read_dataset(path)


@pytest.mark.slow
def test_baseband_peaks_of_simulated_fea_data_are_the_full_rate_peaks(fea: ogm.Dataset) -> None:
    """Every envelope peak of every receiver: the same peaks, times within 0.05 mm of
    range (31 ns of two-way time), values within 0.1 dB."""
    from ogm._baseband_kernel import baseband_peaks

    p = MappingParams.from_dataset(fea).resolved(fea)
    s = _setup(fea, p)
    ex = EchoExtractor(fea, p)
    plan = ex.setup.plan
    assert plan is not None and s.reference is not None
    tol_t = 2 * RANGE_TOL / float(p.group_velocity)
    n = 0
    for first, blk in fea.ascan.iter_chunks(8):
        env, _, _ = _process_chunk(np.asarray(blk), fea.excitation, s.fs, p, None)
        bands = ex.transform(blk)
        for idx in np.ndindex(*env.shape[:-1]):
            t, a = find_peaks_refined(env[idx] / s.reference, s.t0, s.fs, height=s.threshold,
                                      distance=s.distance, start=s.start)  # fmt: skip
            k, b = baseband_peaks(bands.exc[idx], plan.taps, plan.decimation, plan.n_t,
                                  s.reference, s.start, s.threshold, s.distance)  # fmt: skip
            assert k.size == t.size, (first, idx)
            assert np.max(np.abs(s.t0 + k / s.fs - t), initial=0.0) <= tol_t
            assert np.max(np.abs(20 * np.log10(b / a)), initial=0.0) <= AMP_TOL_DB
            n += t.size
    assert n > 200


@pytest.mark.slow
def test_baseband_echo_table_of_simulated_fea_data(fea: ogm.Dataset) -> None:
    """The whole extraction (peaks, two-echo fit, pairing) of the two paths, beam by beam
    (pose, arrangement): the same rows, ranges within 0.05 mm, amplitudes within 0.1 dB.

    Left out: the beams where either path has an echo heard at both receivers within two
    samples of each other (a wall beside the sensor, whose echo reaches the two mirror-
    image receivers together). There the reference's decisions (the two-echo fit's pair
    on a tie between neighbouring samples, the pairing's half-sample minimum delay, the
    two-sided reading) turn on sub-sample differences, and a 1e-6 change of the signal
    (the band-pass's start-up at the record's ends, spread by the Hilbert transform) flips
    them (2 of 111 beams differed there on seed 1 at a 0.1 m step). Such echoes are common
    on this plate (17 of the 57 beams here); at most 40 % of the beams may be left out,
    and of the rest at most 1 % of the rows may differ (on seed 1 at a 0.1 m step, 1 of
    about 270: a fit whose pair moved by half a sample, 0.09 mm)."""
    p = MappingParams.from_dataset(fea)
    a = extract_echoes(fea, p, exact=True)
    b = extract_echoes(fea, p)
    assert len(a) > 50
    both = 2.0 / fea.sample_rate
    n_beams = fea.ascan.shape[0] * fea.ascan.shape[1]
    left_out = compared = differ = 0
    for pose, arr in np.ndindex(*fea.ascan.shape[:2]):
        sa = (a.pose == pose) & (a.arrangement == arr)
        sb = (b.pose == pose) & (b.arrangement == arr)
        together = np.any(np.abs(a.t1[sa] - a.t2[sa]) <= both)
        if together or np.any(np.abs(b.t1[sb] - b.t2[sb]) <= both):
            left_out += 1
            continue
        compared += int(sa.sum())
        if sa.sum() != sb.sum() or np.any(a.direction[sa] != b.direction[sb]):
            differ += max(int(sa.sum()), int(sb.sum()))
            continue
        bad = np.abs(a.range[sa] - b.range[sb]) > RANGE_TOL
        bad |= np.abs(20 * np.log10(b.amplitude[sb] / a.amplitude[sa])) > AMP_TOL_DB
        differ += int(bad.sum())
    assert left_out <= 0.4 * n_beams
    assert compared > 40
    assert differ <= 0.01 * compared


def test_mapping_imports_neither_scipy_signal_nor_optimize(tmp_path: Path) -> None:
    """The map step (echo extraction at baseband, the wall model, the grid) runs on NumPy
    and the compiled kernels: SciPy's signal and optimize packages (about 0.5 s and 130 MB
    of a command's start) stay unimported. (numba itself may load scipy.linalg's BLAS.)"""
    import subprocess
    import sys

    code = (
        "import sys, ogm\n"
        f"ds = ogm.read_dataset({str(DATASET)!r})\n"
        "for model in ('wall', 'cone'):\n"
        "    ogm.build_map(ds, ogm.MappingParams.from_dataset(ds, model=model))\n"
        "print(sorted(m for m in sys.modules if m.startswith(('scipy.signal', 'scipy.optimize',"
        " 'matplotlib'))))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=tmp_path)  # fmt: skip
    assert out.stdout.strip() == "[]", out.stdout


@pytest.mark.parametrize("poses", [2, 5])
def test_extraction_memory_bounds_what_the_extraction_allocates(poses: int, tmp_path: Path) -> None:
    """ogm.budget.extraction_memory against the peak of NumPy's allocations (tracemalloc)
    while the echoes of the stored dataset's first ``poses`` poses are extracted; the
    estimate does not grow past one block."""
    import tracemalloc

    import h5py

    from ogm.budget import extraction_memory

    src = ogm.read_dataset(DATASET)
    path = tmp_path / "part.h5"
    with h5py.File(DATASET, "r") as f, h5py.File(path, "w") as g:
        for k, v in f.attrs.items():
            g.attrs[k] = v
        for name in f:
            if name == "ascan":
                g.create_dataset(name, data=f[name][:poses], chunks=(1, *f[name].shape[1:]))
            elif name == "pose":
                g.create_dataset(name, data=f[name][:poses])
            else:
                f.copy(f[name], g, name=name)
    ds = ogm.read_dataset(path)
    assert ds.ascan.shape[0] == poses and src.ascan.shape[0] == 5
    p = MappingParams.from_dataset(ds).resolved(ds)
    extract_echoes(ds, p)  # compiled kernels loaded before the measurement
    tracemalloc.start()
    try:
        extract_echoes(ds, p)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    estimate = extraction_memory(ds, p)
    assert peak <= estimate, (peak, estimate)
    assert estimate <= 8 * peak  # an estimate, not a blanket
