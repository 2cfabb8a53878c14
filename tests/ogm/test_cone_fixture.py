"""The cone model (the paper's Algorithm 2) reproduces its map of before issue 16, bit for bit.

Outside truth: a map stored at commit e59f4ea, when ``ogm.build_map`` was Algorithm 2
with shadowing and nothing else (issue 16: "``--model cone``, given the same dataset and
the same ``--extent``, reproduces the map of the paper's Algorithm 2 as it stands before
this issue bit-identically").

How the fixture was made (at commit e59f4ea, by ``tests/data/make_cone_fixture.py``)::

    PYTHONPATH=$PWD .venv/bin/python tests/data/make_cone_fixture.py

- ``tests/data/cone-fixture-s0.h5``: ``tests/data/cone-fixture.toml`` simulated with seed
  0 and one worker (the same as ``gwogm simulate tests/data/cone-fixture.toml -o ...
  --seed 0 --workers 1``): a 0.6 x 0.4 m plate with a cut corner and a hole, 5 poses x 3
  arrangements, 0.5 ms records, 40 dB SNR;
- ``tests/data/cone-fixture-map.npz``: ``ogm.build_map(ds,
  MappingParams.from_dataset(ds, extent=(-0.01, -0.01, 0.61, 0.41)))``: ``log_odds``
  (float32, (420, 620)), ``origin``, ``resolution``, the ``extent`` used, the echo table
  as ``echo_<column>`` and the ``commit`` it was made at.

These tests never rewrite the fixture. The map is built with ``model="cone"`` once
``MappingParams`` has a ``model`` field (the default model will be another). The second
test maps the stored echo table, so that a change in echo extraction (which the first
test sees too) is told apart from a change in the mapping.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import ogm
from ogm import MappingParams
from ogm.echoes import EchoTable

DATA = Path(__file__).resolve().parents[1] / "data"
DATASET = DATA / "cone-fixture-s0.h5"
MAP = DATA / "cone-fixture-map.npz"


def _cone_kw() -> dict[str, Any]:
    names = {f.name for f in dataclasses.fields(MappingParams)}
    return {"model": "cone"} if "model" in names else {}


@pytest.fixture(scope="module")
def stored() -> dict[str, np.ndarray]:
    with np.load(MAP) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(scope="module")
def ds() -> ogm.Dataset:
    return ogm.read_dataset(DATASET)


def _params(ds: ogm.Dataset, stored: dict[str, np.ndarray]) -> MappingParams:
    x0, y0, x1, y1 = (float(v) for v in stored["extent"])
    return MappingParams.from_dataset(ds, extent=(x0, y0, x1, y1), **_cone_kw())


def _stored_echoes(stored: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {k.removeprefix("echo_"): v for k, v in stored.items() if k.startswith("echo_")}


def _assert_same_map(m: ogm.OccupancyMap, stored: dict[str, np.ndarray]) -> None:
    want = stored["log_odds"]
    assert m.grid.shape == want.shape
    assert np.array_equal(np.asarray(m.grid.origin, np.float64), stored["origin"])
    assert m.grid.resolution == float(stored["resolution"])
    got = m.log_odds
    assert got.dtype == want.dtype == np.float32
    if got.tobytes() != want.tobytes():
        diff = got != want
        pytest.fail(
            f"log_odds differ in {int(diff.sum())} of {diff.size} cells, largest "
            f"|difference| {float(np.max(np.abs(got - want))):.3g} (first at row, col "
            f"{tuple(int(i) for i in np.argwhere(diff)[0])})"
        )


def _assert_same_echoes(table: EchoTable, stored: dict[str, np.ndarray]) -> None:
    want = _stored_echoes(stored)
    cols = table.columns()
    for name, col in want.items():
        assert name in cols, name
        assert cols[name].dtype == col.dtype, name
        assert cols[name].tobytes() == col.tobytes(), name


def test_the_fixture_is_what_the_docstring_says(
    ds: ogm.Dataset, stored: dict[str, np.ndarray]
) -> None:
    assert str(stored["commit"]).startswith("e59f4ea")
    assert ds.attrs["scenario_id"] == "cone-fixture-v1" and int(ds.attrs["seed"]) == 0
    assert ds.ascan.shape == (5, 3, 2, 5000)
    assert stored["log_odds"].shape == (420, 620) and len(stored["echo_range"]) == 34


def test_cone_map_of_the_stored_dataset_is_bit_identical(
    ds: ogm.Dataset, stored: dict[str, np.ndarray]
) -> None:
    m = ogm.build_map(ds, _params(ds, stored))
    _assert_same_echoes(m.echoes, stored)
    _assert_same_map(m, stored)


def test_cone_map_of_the_stored_echoes_is_bit_identical(
    ds: ogm.Dataset, stored: dict[str, np.ndarray]
) -> None:
    cols = _stored_echoes(stored)
    names = {f.name for f in dataclasses.fields(EchoTable)}
    table = EchoTable(**{k: v for k, v in cols.items() if k in names})
    m = ogm.build_map(ds, _params(ds, stored), echoes=table)
    _assert_same_map(m, stored)
