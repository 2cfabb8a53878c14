"""Wrong values inside well-formed datasets: one line, exit 2, the input untouched.

Each case takes a valid hand-written dataset (tests/ogm/synth.py), breaks one field the
way a user's file or tool would, and runs ``gwogm map`` and ``gwogm plot ascan`` on it:
both must exit 2 with one line that names the field, leave the dataset byte-identical and
leave nothing behind. The reader is the floor's (gwcore.dataset_file); the checks are
the schema's (gwcore.dataset_schema).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
import synth

from gwcore.dataset_file import read_dataset
from gwcore.errors import DatasetFormatError
from gwogm.cli import main

POSES = np.array([[0.3, 0.4, 0.0], [0.5, 0.4, 0.0], [0.7, 0.4, 0.0]])


def _sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _set(name: str, value: Any) -> Callable[[h5py.File], None]:
    def fn(f: h5py.File) -> None:
        f.attrs[name] = value

    return fn


def _replace(name: str, make: Callable[[np.ndarray], np.ndarray]) -> Callable[[h5py.File], None]:
    def fn(f: h5py.File) -> None:
        old = f[name][()]
        del f[name]
        f[name] = make(old)

    return fn


def _nan_at(name: str, index: tuple[int, ...]) -> Callable[[h5py.File], None]:
    def fn(f: h5py.File) -> None:
        a = f[name][()]
        a[index] = np.nan
        f[name][...] = a

    return fn


def _inf_ascan(f: h5py.File) -> None:
    a = f["ascan"][2]
    a[1, 1, 10] = np.inf
    f["ascan"][2] = a


def _complex_ascan(f: h5py.File) -> None:
    a = f["ascan"][()]
    del f["ascan"]
    f.create_dataset("ascan", data=a.astype(np.complex64), chunks=(1, *a.shape[1:]))


def _zero_poses(f: h5py.File) -> None:
    a = f["ascan"][()]
    del f["ascan"], f["pose"]
    f.create_dataset("ascan", data=a[:0], maxshape=(None, *a.shape[1:]), chunks=(1, *a.shape[1:]))
    f["pose"] = np.zeros((0, 3))


def _one_sample(f: h5py.File) -> None:
    a = f["ascan"][()]
    del f["ascan"], f["time"]
    f.create_dataset("ascan", data=a[..., :1], chunks=(1, *a.shape[1:3], 1))
    f["time"] = np.zeros(1)


def _unwritten_poses(f: h5py.File) -> None:
    """A header claiming 1000 poses of which the file stores 3 (missing chunks)."""
    a = f["ascan"][()]
    del f["ascan"], f["pose"]
    d = f.create_dataset("ascan", shape=(1000, *a.shape[1:]), dtype="f4", chunks=(1, *a.shape[1:]))
    d[:3] = a
    f["pose"] = np.zeros((1000, 3))


def _unfinished(f: h5py.File) -> None:
    f.attrs["_poses_done"] = np.int64(2)


CASES: list[tuple[str, Callable[[h5py.File], None], str]] = [
    ("nan-ascan", _nan_at("ascan", (2, 1, 0, 100)), "ascan.*pose 2"),
    ("inf-ascan", _inf_ascan, "ascan.*pose 2"),
    ("nan-pose", _nan_at("pose", (1, 0)), "'pose'"),
    ("inf-heading", _replace("pose", lambda a: np.where(a == 0, np.inf, a)), "'pose'"),
    ("nan-arrangement", _nan_at("arrangement", (1,)), "'arrangement'"),
    ("nan-offset", _nan_at("receiver_offset", (0, 1)), "'receiver_offset'"),
    ("nan-generator", _nan_at("generator_offset", (0,)), "'generator_offset'"),
    ("nan-time", _nan_at("time", (5,)), "'time'"),
    ("reversed-time", _replace("time", lambda t: t[::-1].copy()), "'time'.*increasing"),
    ("time-in-samples", _replace("time", lambda t: np.arange(t.size, dtype=float)), "sample_rate"),
    ("one-sample", _one_sample, "time sample"),
    ("sample-rate-zero", _set("sample_rate", 0.0), "sample_rate"),
    ("sample-rate-nan", _set("sample_rate", np.nan), "sample_rate"),
    ("sample-rate-huge", _set("sample_rate", 1e30), "sample_rate"),
    ("sample-rate-text", _set("sample_rate", "10 MHz"), "sample_rate.*string"),
    ("sample-rate-disagrees", _set("sample_rate", 5e6), "sample_rate.*time axis"),
    ("velocity-zero", _set("group_velocity", 0.0), "group_velocity"),
    ("velocity-negative", _set("group_velocity", -3200.0), "group_velocity"),
    ("velocity-nan", _set("group_velocity", np.nan), "group_velocity"),
    ("velocity-text", _set("group_velocity", "fast"), "group_velocity.*string"),
    ("velocity-array", _set("group_velocity", np.array([3200.0, 3300.0])), "group_velocity"),
    ("beta-nan", _set("beta", np.nan), "beta"),
    ("beta-100deg", _set("beta", np.radians(100.0)), "beta"),
    ("dead-zone-nan", _set("dead_zone", np.nan), "dead_zone"),
    ("dead-zone-negative", _set("dead_zone", -1e-6), "dead_zone"),
    ("reference-distance-nan", _set("reference_distance", np.nan), "reference_distance"),
    ("reference-distance-zero", _set("reference_distance", 0.0), "reference_distance"),
    ("version-1.5", _set("format_version", 1.5), "format_version"),
    ("version-text", _set("format_version", "1"), "format_version"),
    ("unfinished-part", _unfinished, "unfinished"),
    ("zero-poses", _zero_poses, "no pose"),
    ("complex-ascan", _complex_ascan, "complex"),
    ("unwritten-poses", _unwritten_poses, "claims 1000 poses"),
]


@pytest.fixture(scope="module")
def good(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return synth.write_dataset(tmp_path_factory.mktemp("good") / "d.h5", POSES, with_truth=True)


def _broken(good: Path, tmp_path: Path, fn: Callable[[h5py.File], None]) -> Path:
    p = tmp_path / "bad.h5"
    p.write_bytes(good.read_bytes())
    with h5py.File(p, "a") as f:
        fn(f)
    return p


@pytest.mark.parametrize(("name", "fn", "words"), CASES, ids=[c[0] for c in CASES])
def test_map_and_plot_refuse_with_one_line(good, tmp_path, capsys, name, fn, words):
    p = _broken(good, tmp_path, fn)
    before = _sha(p)
    for argv in (
        ["map", str(p), "-o", str(tmp_path / "m.h5")],
        [
            "plot",
            "ascan",
            str(p),
            "--pose",
            "2",
            "--arrangement",
            "1",
            "-o",
            str(tmp_path / "a.png"),
        ],
    ):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1, err
        assert str(p) in err
        import re

        assert re.search(words, err), (words, err)
    assert _sha(p) == before
    assert sorted(q.name for q in tmp_path.iterdir()) == ["bad.h5"]


def test_the_good_file_maps(good, tmp_path):
    """The cases above fail for their field, not because the base file is bad."""
    assert main(["map", str(good), "-o", str(tmp_path / "m.h5")]) == 0


def test_a_corrupt_chunk_is_named(good, tmp_path, capsys):
    """A deflated chunk overwritten with garbage: one line naming the poses."""
    p = tmp_path / "c.h5"
    with h5py.File(good, "r") as g, h5py.File(p, "w") as f:
        for k, v in g.attrs.items():
            f.attrs[k] = v
        for name in g:
            if name != "ascan" and isinstance(g[name], h5py.Dataset):
                f[name] = g[name][()]
        f.create_dataset("ascan", data=g["ascan"][()], chunks=(1, *g["ascan"].shape[1:]),
                         compression="gzip")  # fmt: skip
    with h5py.File(p, "r") as f:
        info = f["ascan"].id.get_chunk_info(1)
    raw = bytearray(p.read_bytes())
    raw[info.byte_offset : info.byte_offset + 64] = b"\xff" * 64
    p.write_bytes(bytes(raw))
    assert main(["map", str(p), "-o", str(tmp_path / "m.h5")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "ascan" in err and "poses" in err, err
    assert not (tmp_path / "m.h5").exists()


def test_map_does_not_read_truth(good, tmp_path):
    """A broken truth group does not stop mapping, and the map is unchanged."""
    ok = tmp_path / "ok.h5"
    assert main(["map", str(good), "-o", str(ok)]) == 0
    p = _broken(
        good, tmp_path, lambda f: (f.__delitem__("truth"), f.create_dataset("truth", data=1))
    )
    out = tmp_path / "m.h5"
    assert main(["map", str(p), "-o", str(out)]) == 0
    with h5py.File(ok, "r") as a, h5py.File(out, "r") as b:
        assert np.array_equal(a["log_odds"][()], b["log_odds"][()])


def test_a_folder_and_an_unreadable_file(tmp_path, capsys, monkeypatch, good):
    assert main(["map", str(tmp_path), "-o", str(tmp_path / "m.h5")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "folder" in err, err
    # as root every file is readable, so the permission check is exercised by its answer
    import os

    real = os.access
    monkeypatch.setattr(os, "access", lambda p, m: False if str(p) == str(good) else real(p, m))
    with pytest.raises(DatasetFormatError, match="permission denied"):
        read_dataset(good)
