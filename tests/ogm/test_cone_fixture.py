"""The cone model (the paper's Algorithm 2) reproduces its map of before issue 16.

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

Tolerances instead of bit identity (stated here, measured at the commit that set them):

- At d9229f7 (main before the baseband extraction) the map of the stored echoes already
  differed from the fixture by rounding: 1560 of 260 400 cells, at most 2.4e-7 in
  log-odds, and the full-rate echoes by 3e-12 mm. ``ROUNDING`` bounds both.
- The default extraction runs at a complex baseband (:mod:`ogm.baseband`); its echoes
  are the stored ones within 0.005 mm of range and 2e-5 dB of amplitude (the issue's
  tolerance: 0.05 mm, 0.1 dB), and the map built from them differs from the fixture by
  more than ``ROUNDING`` in 17 cells (cells on the edge of an echo's arc, which a range
  moved by a few um takes in or out), 5 of them changing class. The full-rate reference
  (``exact=True``) keeps reproducing the fixture within rounding.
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


#: Rounding: largest |log-odds| and relative echo-column difference taken as equal.
ROUNDING = 1e-6
#: The baseband echoes' tolerances (issue 18): m of range, dB of amplitude.
RANGE_TOL, AMP_TOL_DB = 0.05e-3, 0.1


def _assert_same_map(
    m: ogm.OccupancyMap, stored: dict[str, np.ndarray], *, moved: int = 0, reclassified: int = 0
) -> None:
    """The map is the stored one within ``ROUNDING``, except in at most ``moved`` cells,
    of which at most ``reclassified`` change class (occupied / free / unknown)."""
    want = stored["log_odds"]
    assert m.grid.shape == want.shape
    assert np.array_equal(np.asarray(m.grid.origin, np.float64), stored["origin"])
    assert m.grid.resolution == float(stored["resolution"])
    got = m.log_odds
    assert got.dtype == want.dtype == np.float32
    diff = np.abs(got.astype(np.float64) - want) > ROUNDING
    if int(diff.sum()) > moved:
        pytest.fail(
            f"log_odds differ in {int(diff.sum())} of {diff.size} cells (at most {moved} "
            f"allowed), largest |difference| {float(np.max(np.abs(got - want))):.3g} (first "
            f"at row, col {tuple(int(i) for i in np.argwhere(diff)[0])})"
        )
    changed = int(np.count_nonzero(ogm.classify(got) != ogm.classify(want)))
    assert changed <= reclassified, changed


def _assert_same_echoes(
    table: EchoTable, stored: dict[str, np.ndarray], *, exact: bool = True
) -> None:
    """The stored echo table: the same rows, every column within rounding (``exact``) or
    ranges within ``RANGE_TOL`` and amplitudes within ``AMP_TOL_DB`` (times within the
    range's two-way time, positions as stored)."""
    want = _stored_echoes(stored)
    cols = table.columns()
    for name, col in want.items():
        assert name in cols, name
        assert cols[name].dtype == col.dtype, name
        assert cols[name].shape == col.shape, name
        got = cols[name]
        if name in ("pose", "arrangement", "direction", "x", "y", "theta") or got.dtype.kind != "f":
            assert got.tobytes() == col.tobytes(), name
        elif exact or name == "snr_db":
            if exact:
                np.testing.assert_allclose(got, col, rtol=ROUNDING, err_msg=name)
        elif name == "range":
            assert np.max(np.abs(got - col), initial=0.0) <= RANGE_TOL
        elif name == "amplitude":
            assert np.max(np.abs(20 * np.log10(got / col)), initial=0.0) <= AMP_TOL_DB
        else:  # t1, t2
            assert np.max(np.abs(got - col), initial=0.0) <= 2 * RANGE_TOL / 3200.0, name


def test_the_fixture_is_what_the_docstring_says(
    ds: ogm.Dataset, stored: dict[str, np.ndarray]
) -> None:
    assert str(stored["commit"]).startswith("e59f4ea")
    assert ds.attrs["scenario_id"] == "cone-fixture-v1" and int(ds.attrs["seed"]) == 0
    assert ds.ascan.shape == (5, 3, 2, 5000)
    assert stored["log_odds"].shape == (420, 620) and len(stored["echo_range"]) == 34


def test_cone_map_of_the_stored_dataset(ds: ogm.Dataset, stored: dict[str, np.ndarray]) -> None:
    m = ogm.build_map(ds, _params(ds, stored))
    _assert_same_echoes(m.echoes, stored, exact=False)
    _assert_same_map(m, stored, moved=24, reclassified=8)


def test_cone_map_of_the_stored_dataset_full_rate_extraction(
    ds: ogm.Dataset, stored: dict[str, np.ndarray]
) -> None:
    from ogm.echoes import extract_echoes

    p = _params(ds, stored)
    table = extract_echoes(ds, p, exact=True)
    _assert_same_echoes(table, stored)
    _assert_same_map(ogm.build_map(ds, p, echoes=table), stored)


def test_cone_map_of_the_stored_echoes(ds: ogm.Dataset, stored: dict[str, np.ndarray]) -> None:
    cols = _stored_echoes(stored)
    names = {f.name for f in dataclasses.fields(EchoTable)}
    table = EchoTable(**{k: v for k, v in cols.items() if k in names})
    m = ogm.build_map(ds, _params(ds, stored), echoes=table)
    _assert_same_map(m, stored)
