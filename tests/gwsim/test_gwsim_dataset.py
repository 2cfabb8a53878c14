"""Dataset files: contract layout, determinism, worker independence, atomic writes,
resume after SIGKILL, and memory that does not grow with the number of poses."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
import tracemalloc
from pathlib import Path

import h5py
import numpy as np
import pytest
from simcases import rectangle

import scenarios
from gwcore.errors import OutputError
from gwsim.dataset import part_path
from gwsim.errors import SimulationInputError
from gwsim.simulate import simulate_dataset


def _line(n_poses: int, duration: float = 0.6e-3):
    step = 1.2 / (n_poses - 1)
    return rectangle(
        duration=duration, order=2, snr=30.0, step=step, path="[[0.4, 0.5], [1.6, 0.5]]"
    )


def _content(path: Path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:

        def visit(name: str, obj: object) -> None:
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]

        f.visititems(visit)
        for k, v in f.attrs.items():
            out[f"@{k}"] = v
    return out


def _assert_same(a: Path, b: Path) -> None:
    ca, cb = _content(a), _content(b)
    assert ca.keys() == cb.keys()
    for k in ca:
        va, vb = ca[k], cb[k]
        if isinstance(va, np.ndarray):
            assert va.dtype == vb.dtype and va.shape == vb.shape, k
            assert np.array_equal(va, vb), k
        else:
            assert va == vb, k


def test_contract_layout(tmp_path: Path) -> None:
    """Names, shapes and attributes of docs/design.md, "Dataset file"; xarray opens it with
    named dims."""
    xr = pytest.importorskip("xarray")
    s = _line(4)
    out = simulate_dataset(s, tmp_path / "d.h5", seed=3, workers=1, progress=False)
    with h5py.File(out, "r") as f:
        assert f.attrs["format"] == "gwogm.dataset" and f.attrs["format_version"] == 1
        for key in ("software", "scenario_id", "scenario_toml", "seed", "group_velocity", "beta"):
            assert key in f.attrs
        assert f.attrs["group_velocity"] == pytest.approx(3200.0)
        P, A, R = 4, 1, 2
        assert f["ascan"].shape[:3] == (P, A, R) and f["ascan"].dtype == np.float32
        assert f["pose"].shape == (P, 3)
        assert f["receiver_offset"].shape == (R, 2) and f["generator_offset"].shape == (2,)
        assert f["time"].shape == (f["ascan"].shape[3],)
        cols = set(f["truth/arrivals"].keys()) - {"row"}
        assert cols == {
            "pose",
            "arrangement",
            "receiver",
            "mode",
            "kind",
            "order",
            "time",
            "amplitude",
            "path_length",
            "reflectors",
        }
        assert set(f["truth/reflectors"].keys()) >= {"x0", "y0", "x1", "y1", "kind", "id"}
        assert "_poses_done" not in f.attrs
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds["ascan"].dims == ("pose", "arrangement", "receiver", "time")
    assert ds["pose"].shape == (4, 3)
    ds.close()


def test_same_seed_same_bits_any_workers(tmp_path: Path) -> None:
    s = _line(6)
    a = simulate_dataset(s, tmp_path / "a.h5", seed=11, workers=1, progress=False)
    b = simulate_dataset(s, tmp_path / "b.h5", seed=11, workers=2, progress=False)
    _assert_same(a, b)
    c = simulate_dataset(s, tmp_path / "c.h5", seed=12, workers=1, progress=False)
    with h5py.File(a) as fa, h5py.File(c) as fc:
        assert not np.array_equal(fa["ascan"][()], fc["ascan"][()])


def test_same_bits_any_workers_with_near_field_direct_coupling(tmp_path: Path) -> None:
    """The exact direct coupling is cached per sensor offset; the offset comes from each
    pose's path geometry with ~1e-16 m of rounding, so the cached value must not depend on
    which pose a worker simulated first (it did: truth/arrivals/amplitude differed by
    1e-15 between 1 and 2 workers on this 19-pose path with a turn)."""
    s = scenarios.load(
        "paper-lab-plate-v1",
        {
            "robot.path": [[0.25, 0.3], [0.75, 0.3], [0.75, 0.7]],
            "acquisition.duration": 0.6e-3,
            "robot.step": 0.05,
        },
    )
    a = simulate_dataset(s, tmp_path / "a.h5", seed=1, workers=1, progress=False)
    b = simulate_dataset(s, tmp_path / "b.h5", seed=1, workers=2, progress=False)
    _assert_same(a, b)


def test_failed_run_leaves_no_output(tmp_path: Path) -> None:
    with pytest.raises(OutputError):
        simulate_dataset(_line(3), tmp_path / "missing" / "d.h5", progress=False)
    with pytest.raises(SimulationInputError):
        simulate_dataset(_line(3), tmp_path / "d.h5", workers=0, progress=False)
    assert list(tmp_path.iterdir()) == []


_CHILD = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {tests!r})
    from simcases import rectangle
    import time
    from gwsim.simulate import PoseSimulator, simulate_dataset
    run = PoseSimulator.run_pose
    def slow(self, i, seed):  # slow enough to be killed mid-way, same results
        time.sleep(0.02)
        return run(self, i, seed)
    PoseSimulator.run_pose = slow
    s = rectangle(duration=0.6e-3, order=2, snr=30.0, step=1.2 / 299,
                  path="[[0.4, 0.5], [1.6, 0.5]]")
    simulate_dataset(s, {out!r}, seed=5, workers=1, progress=False)
    """
)


def test_resume_after_sigkill_gives_identical_file(tmp_path: Path) -> None:
    """Kill -9 a run mid-way: nothing appears at the output path; --resume continues from
    the flushed poses and the finished file equals an uninterrupted run's."""
    out = tmp_path / "killed.h5"
    code = _CHILD.format(tests=str(Path(__file__).parent), out=str(out))
    proc = subprocess.Popen([sys.executable, "-c", code])
    part = part_path(out)
    done = 0
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)
            if part.exists():
                try:
                    with h5py.File(part, "r", locking=False) as f:
                        done = int(f.attrs.get("_poses_done", 0))
                except (OSError, KeyError, RuntimeError):
                    continue  # caught the writer mid-flush; look again
                if done >= 20:
                    break
        assert proc.poll() is None, "the run finished before it could be killed"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert done >= 20
    assert not out.exists()
    assert part.exists()
    s = _line(300)
    simulate_dataset(s, out, seed=5, workers=2, resume=True, progress=False)
    assert out.exists() and not part.exists()
    ref = simulate_dataset(s, tmp_path / "straight.h5", seed=5, workers=2, progress=False)
    _assert_same(out, ref)


def test_resume_refuses_a_different_run(tmp_path: Path) -> None:
    s = _line(3)
    out = tmp_path / "d.h5"
    simulate_dataset(s, out, seed=1, workers=1, progress=False)
    os.replace(out, part_path(out))
    with h5py.File(part_path(out), "r+") as f:
        f.attrs["_poses_done"] = np.int64(1)
        f.attrs["_arrival_rows"] = np.int64(0)
    with pytest.raises(OutputError, match="seed"):
        simulate_dataset(s, out, seed=2, workers=1, resume=True, progress=False)


def test_memory_does_not_grow_with_poses(tmp_path: Path) -> None:
    """Peak traced Python/NumPy memory of a 60-pose run stays within 1.5x of a 10-pose
    run: A-scans are written pose by pose, never held for the whole dataset (a 60-pose
    dataset's A-scans alone are 6x the 10-pose ones)."""
    # warm up first: numba compiles its kernels on first use (cached on disk afterwards)
    simulate_dataset(_line(3), tmp_path / "warm.h5", seed=0, workers=1, progress=False)
    peaks = []
    for n in (10, 60):
        s = _line(n)
        tracemalloc.start()
        simulate_dataset(s, tmp_path / f"m{n}.h5", seed=0, workers=1, progress=False)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    with h5py.File(tmp_path / "m60.h5") as f:
        total = f["ascan"].size * 4
    assert peaks[1] < 1.5 * peaks[0]
    assert peaks[1] < total


def test_chunks_that_do_not_deflate_are_stored_raw_and_read_back_exactly(tmp_path: Path) -> None:
    """Noise-like float32 A-scans deflate to ~0.9 (zlib level 1 after the byte shuffle):
    such a chunk is stored raw with its HDF5 filter mask set, a quantised (ADC-like) one
    deflated; h5py (the HDF5 library's own pipeline, an outside reader) returns both
    exactly, and xarray/netCDF readers go through the same library."""
    from gwcore.dataset_file import RAW_CHUNK_MASK, RawChunk, encode_chunk

    rng = np.random.default_rng(0)
    noise = rng.normal(size=(3, 2, 20_000)).astype(np.float32)
    quantised = (np.round(noise * 200) / 2048).astype(np.float32)  # an 12-bit-like grid
    raw, packed = encode_chunk(noise, 0), encode_chunk(quantised, 1)
    assert isinstance(raw, RawChunk) and raw == noise.astype("<f4").tobytes()
    assert not isinstance(packed, RawChunk) and len(packed) < 0.5 * quantised.nbytes
    path = tmp_path / "chunks.h5"
    with h5py.File(path, "w") as f:
        d = f.create_dataset(
            "ascan", shape=(2, 3, 2, 20_000), dtype=np.float32, chunks=(1, 3, 2, 20_000),
            compression="gzip", compression_opts=1, shuffle=True,
        )  # fmt: skip
        d.id.write_direct_chunk((0, 0, 0, 0), bytes(raw), filter_mask=RAW_CHUNK_MASK)
        d.id.write_direct_chunk((1, 0, 0, 0), packed, filter_mask=0)
    with h5py.File(path, "r") as f:
        assert np.array_equal(f["ascan"][0], noise)
        assert np.array_equal(f["ascan"][1], quantised)
        assert f["ascan"].id.read_direct_chunk((0, 0, 0, 0))[0] == RAW_CHUNK_MASK


def test_a_simulated_noisy_dataset_reads_back_like_its_poses(tmp_path: Path) -> None:
    """End to end: a dataset of noisy poses (raw chunks) equals the simulator's A-scans."""
    from gwsim.simulate import PoseSimulator

    s = _line(3)
    out = simulate_dataset(s, tmp_path / "d.h5", seed=4, workers=1, progress=False)
    sim = PoseSimulator(s)
    with h5py.File(out, "r") as f:
        for i in range(3):
            assert np.array_equal(f["ascan"][i], sim.run_pose(i, 4).ascan)
