"""Broken map files: ``gwogm score`` exits 2 with one line naming the field.

A valid map is made from a hand-written dataset (tests/ogm/synth.py); each case breaks
one field of it as a user's tool might. The checks are the floor's
(gwcore.map_file.read_map_content) and, for the recorded mapping parameters, ogm's
(ogm.params.check_parameter_types).
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
import synth

import ogm
from gwcore.errors import MapFormatError
from gwogm.cli import main

POSES = np.array([[0.3, 0.4, 0.0], [0.5, 0.4, 0.0]])


def _set_root(name: str, value: Any) -> Callable[[h5py.File], None]:
    def fn(f: h5py.File) -> None:
        f.attrs[name] = value

    return fn


def _set_grid(name: str, value: Any) -> Callable[[h5py.File], None]:
    def fn(f: h5py.File) -> None:
        f["log_odds"].attrs[name] = value

    return fn


def _nan_cell(f: h5py.File) -> None:
    a = f["log_odds"][()]
    a[3, 4] = np.nan
    f["log_odds"][...] = a


def _column(name: str, data: Any) -> Callable[[h5py.File], None]:
    def fn(f: h5py.File) -> None:
        del f["echoes"][name]
        f["echoes"][name] = data

    return fn


def _wall_column(name: str, data: Any) -> Callable[[h5py.File], None]:
    def fn(f: h5py.File) -> None:
        del f["walls"][name]
        if data is not None:
            f["walls"][name] = data

    return fn


def _label(value: int, dtype: Any) -> Callable[[h5py.File], None]:
    def fn(f: h5py.File) -> None:
        n = f["echoes"]["range"].shape[0]
        del f["echoes"]["label"]
        f["echoes"]["label"] = np.full(n, value, dtype=dtype)

    return fn


def _echoes_as(data: Any) -> Callable[[h5py.File], None]:
    def fn(f: h5py.File) -> None:
        del f["echoes"]
        f["echoes"] = data

    return fn


CASES: list[tuple[str, Callable[[h5py.File], None], str]] = [
    ("echoes-scalar", _echoes_as(1.0), "'echoes' must be a group"),
    ("echoes-2d", _echoes_as(np.zeros((2, 2))), "'echoes' must be a group"),
    ("label-out-of-int8", _label(300, np.int16), "'label'.*int8"),
    ("label-below-minus-one", _label(-5, np.int8), "'label'.*-1"),
    ("version-text", _set_root("format_version", "1"), "format_version"),
    ("version-1.5", _set_root("format_version", 1.5), "format_version"),
    ("origin-shape", _set_grid("origin", np.zeros(3)), "origin"),
    ("origin-nan", _set_grid("origin", np.array([np.nan, 0.0])), "origin"),
    ("origin-text", _set_grid("origin", "0, 0"), "origin"),
    ("resolution-text", _set_grid("resolution", "1 mm"), "resolution.*string"),
    ("resolution-inf", _set_grid("resolution", np.inf), "resolution"),
    ("resolution-zero", _set_grid("resolution", 0.0), "resolution"),
    ("nan-log-odds", _nan_cell, "log_odds.*NaN"),
    ("echo-column-text", _column("range", np.array(["a", "b"], dtype=object)), "'range'"),
    ("echo-column-2d", _column("x", np.zeros((2, 2))), "'x'"),
    ("echo-column-float-pose", _column("pose", np.zeros(1)), "'pose'"),
    ("param-text", _set_root("param_threshold_db", "low"), "threshold_db"),
    ("param-nan", _set_root("param_alpha", np.nan), "alpha"),
    ("param-bool-float", _set_root("param_shadowing", 1.5), "shadowing"),
    ("cell-updates-text", _set_root("param_cell_updates", "many"), "cell_updates"),
    ("wall-column-missing", _wall_column("residual", None), "wall table lacks.*residual"),
    ("wall-column-nan", _wall_column("x0", np.array([np.nan])), "wall column 'x0'.*NaN"),
    ("wall-column-float-support", _wall_column("support", np.zeros(1)), "'support'"),
    ("wall-columns-lengths", _wall_column("y1", np.zeros(1001)), "wall columns differ"),
]


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("map")
    ds = synth.write_dataset(d / "d.h5", POSES)
    ogm.map_file(ds, d / "m.h5", model="cone")  # few poses: the cone map has walls
    return ds, d / "m.h5"


@pytest.mark.parametrize(("name", "fn", "words"), CASES, ids=[c[0] for c in CASES])
def test_score_refuses_with_one_line(made, tmp_path, capsys, name, fn, words):
    ds, good = made
    p = tmp_path / "bad.h5"
    p.write_bytes(good.read_bytes())
    with h5py.File(p, "a") as f:
        fn(f)
    before = hashlib.sha256(p.read_bytes()).hexdigest()
    assert main(["score", str(p), "--dataset", str(ds), "--json", str(tmp_path / "s.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(p) in err, err
    assert re.search(words, err), (words, err)
    assert hashlib.sha256(p.read_bytes()).hexdigest() == before
    assert sorted(q.name for q in tmp_path.iterdir()) == ["bad.h5"]


def test_the_good_map_reads(made):
    m = ogm.read_map(made[1])
    assert m.log_odds.shape == m.grid.shape and len(m.echoes) > 0
    assert m.walls is not None and len(m.walls) > 0


def test_a_map_without_walls_reads(made, tmp_path):
    """Map files written before the walls group still read (walls None)."""
    p = tmp_path / "old.h5"
    p.write_bytes(made[1].read_bytes())
    with h5py.File(p, "a") as f:
        del f["walls"]
    assert ogm.read_map(p).walls is None


def test_binary_and_foreign_files(tmp_path):
    junk = tmp_path / "junk.h5"
    junk.write_bytes(bytes(range(256)) * 64)
    with pytest.raises(MapFormatError, match="not an HDF5 file"):
        ogm.read_map(junk)
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.attrs["format"] = "gwogm.dataset"
    with pytest.raises(MapFormatError, match="not a gwogm map"):
        ogm.read_map(other)
