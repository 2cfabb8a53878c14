"""The map step reads no truth: deleting it from a dataset leaves the map bit-identical.

Outside truth: the rule of docs/design.md and issue 16, item 5 -- the map may depend only
on the A-scans, the believed poses, arrangements, sensor offsets, excitation/reference,
``beta``, group velocity and dead zone (and the ``[mapping]`` table of the scenario, the
mapping parameters a dataset carries). So a copy of a dataset without its ``/truth``
group and without the plate's geometry in ``scenario_toml`` (outline, holes, cut edges,
welds) must give the same map, bit for bit, as the original, with the automatic extent
(no ``extent`` given: the case where the plate outline used to be read). A stricter copy
keeps only the ``[mapping]`` table of the scenario.

The dataset is the stored one of ``tests/ogm/test_cone_fixture.py``
(``tests/data/cone-fixture-s0.h5``: a plate with a cut corner and a hole, whose outline
box is not the box of its poses and echoes, so an extent taken from the outline shows).
The dataset reader accepts both copies as they are: a measured dataset has no
``/truth`` and may have no scenario at all.
"""

from __future__ import annotations

import dataclasses
import shutil
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
import tomli_w

import ogm
from ogm import MappingParams

DATASET = Path(__file__).resolve().parents[1] / "data" / "cone-fixture-s0.h5"
#: The plate's geometry: keys of ``[plate]`` besides its thickness, and the weld tables.
GEOMETRY_KEYS = ("outline", "holes", "cut_edges")


def _without_geometry(doc: dict[str, Any]) -> dict[str, Any]:
    out = {k: v for k, v in doc.items() if k != "weld"}
    out["plate"] = {k: v for k, v in doc["plate"].items() if k not in GEOMETRY_KEYS}
    return out


def _mapping_only(doc: dict[str, Any]) -> dict[str, Any]:
    return {"mapping": doc["mapping"]}


def _stripped_copy(src: Path, dst: Path, strip: Callable[[dict[str, Any]], dict[str, Any]]) -> Path:
    """``src`` copied to ``dst`` without ``/truth`` and with ``strip`` of its scenario."""
    shutil.copyfile(src, dst)
    with h5py.File(dst, "r+") as f:
        del f["truth"]
        text = f.attrs["scenario_toml"]
        doc = tomllib.loads(text if isinstance(text, str) else text.decode())
        f.attrs["scenario_toml"] = tomli_w.dumps(strip(doc))
    return dst


def _model_kw() -> list[dict[str, Any]]:
    """The default model, and the cone model once ``MappingParams`` has a ``model``."""
    names = {f.name for f in dataclasses.fields(MappingParams)}
    return [{}] + ([{"model": "cone"}] if "model" in names else [])


def _map(path: Path, kw: dict[str, Any]) -> ogm.OccupancyMap:
    ds = ogm.read_dataset(path)
    return ogm.build_map(ds, MappingParams.from_dataset(ds, **kw))


@pytest.fixture(scope="module", params=_model_kw(), ids=lambda kw: kw.get("model", "default"))
def original(request: pytest.FixtureRequest) -> tuple[dict[str, Any], ogm.OccupancyMap]:
    kw: dict[str, Any] = request.param
    return kw, _map(DATASET, kw)


@pytest.mark.parametrize("strip", [_without_geometry, _mapping_only])
def test_map_without_truth_is_bit_identical(
    tmp_path: Path,
    original: tuple[dict[str, Any], ogm.OccupancyMap],
    strip: Callable[[dict[str, Any]], dict[str, Any]],
) -> None:
    kw, want = original
    copy = _stripped_copy(DATASET, tmp_path / "no-truth.h5", strip)
    ds = ogm.read_dataset(copy)
    assert ds.scenario_section("plate").get("outline") is None
    with h5py.File(copy, "r") as f:
        assert "truth" not in f
    got = ogm.build_map(ds, MappingParams.from_dataset(ds, **kw))
    assert got.grid.shape == want.grid.shape
    assert np.array_equal(np.asarray(got.grid.origin), np.asarray(want.grid.origin))
    assert got.grid.resolution == want.grid.resolution
    assert got.log_odds.dtype == want.log_odds.dtype
    assert got.log_odds.tobytes() == want.log_odds.tobytes()
    for name, col in want.echoes.columns().items():
        assert got.echoes.columns()[name].tobytes() == col.tobytes(), name
    assert got.params == want.params


def _believed_box(m: ogm.OccupancyMap, ds: ogm.Dataset) -> tuple[float, float, float, float]:
    """The box of the generator positions and echo on-axis points, computed here from
    the poses and the echo table (independently of ogm.mapping)."""
    c, s = np.cos(ds.pose[:, 2:3] + ds.arrangement), np.sin(ds.pose[:, 2:3] + ds.arrangement)
    gx, gy = ds.generator_offset
    xs = [(ds.pose[:, 0:1] + gx * c - gy * s).ravel()]
    ys = [(ds.pose[:, 1:2] + gx * s + gy * c).ravel()]
    e = m.echoes
    z_max = float(m.params["z_max"])
    keep = e.range < z_max
    assert keep.sum() > 10
    xs.append(e.x[keep] + e.range[keep] * np.cos(e.theta[keep]))
    ys.append(e.y[keep] + e.range[keep] * np.sin(e.theta[keep]))
    x, y = np.concatenate(xs), np.concatenate(ys)
    return float(x.min()), float(y.min()), float(x.max()), float(y.max())


def test_automatic_extent_is_the_believed_box_plus_margin() -> None:
    """Issue 16, item 5, cone model: the smallest box of the believed generator positions
    and the echoes' on-axis points, grown by ``margin``, its origin snapped down."""
    ds = ogm.read_dataset(DATASET)
    p = MappingParams.from_dataset(ds, model="cone")
    m = ogm.build_map(ds, p)
    x0, y0, x1, y1 = _believed_box(m, ds)
    res, margin = m.grid.resolution, p.margin
    ox, oy = m.grid.origin
    assert ox == pytest.approx(np.floor((x0 - margin) / res) * res, abs=1e-12)
    assert oy == pytest.approx(np.floor((y0 - margin) / res) * res, abs=1e-12)
    gx0, gy0, gx1, gy1 = m.grid.extent
    assert x1 + margin <= gx1 + 1e-9 < x1 + margin + res + 1e-9
    assert y1 + margin <= gy1 + 1e-9 < y1 + margin + res + 1e-9
    # the fixture plate is 0.6 x 0.4 m: its outline box plus the margin is not this grid
    assert m.grid.extent != pytest.approx((-0.05, -0.05, 0.65, 0.45), abs=1e-6)


def test_memory_budget_grid_holds_the_map_grid() -> None:
    """:func:`ogm.budget.map_memory` counts a grid, made before any echo exists, that
    holds the map's grid (the box of the generator positions grown by ``z_max``)."""
    from ogm.budget import _grid

    ds = ogm.read_dataset(DATASET)
    for z_max in (3.0, 0.3):  # 0.3 m: the farthest echoes are cut
        p = MappingParams.from_dataset(ds, z_max=z_max)
        m = ogm.build_map(ds, p)
        cells, w, h = _grid(ds, p.resolved(ds))
        gx0, gy0, gx1, gy1 = m.grid.extent
        assert gx1 - gx0 <= w + p.resolution and gy1 - gy0 <= h + p.resolution
        assert m.log_odds.size <= cells


def test_wall_model_extent_is_the_box_of_generators_and_walls() -> None:
    """Wall model: the box of the believed generator positions and the walls' ends (and
    point reflectors) plus ``margin``: every wall end lies inside the grid, and the grid
    lies inside the cone model's (echo on-axis points) box."""
    ds = ogm.read_dataset(DATASET)
    p = MappingParams.from_dataset(ds, wall_min_support=3)  # 5 poses: walls of 3-5 echoes
    m = ogm.build_map(ds, p)
    assert m.walls is not None and len(m.walls) > 0
    seg = m.walls.segments
    c, s = np.cos(ds.pose[:, 2:3] + ds.arrangement), np.sin(ds.pose[:, 2:3] + ds.arrangement)
    gx, gy = ds.generator_offset
    xs = np.concatenate([(ds.pose[:, 0:1] + gx * c - gy * s).ravel(), seg[:, 0], seg[:, 2]])
    ys = np.concatenate([(ds.pose[:, 1:2] + gx * s + gy * c).ravel(), seg[:, 1], seg[:, 3]])
    x0, y0, x1, y1 = m.grid.extent
    res, margin = m.grid.resolution, p.margin
    assert x0 <= xs.min() - margin + 1e-9 and y0 <= ys.min() - margin + 1e-9
    # points reflectors may widen it, by no more than their distance: the cone's box is
    # wider (it holds every echo's on-axis point, ghosts included)
    cone = ogm.build_map(ds, MappingParams.from_dataset(ds, model="cone"))
    cx0, cy0, cx1, cy1 = cone.grid.extent
    assert cx0 <= x0 + res and cy0 <= y0 + res and x1 <= cx1 + res and y1 <= cy1 + res
    assert x1 >= xs.max() + margin - 1e-9 and y1 >= ys.max() + margin - 1e-9
