"""ogm.OnlineMapper: one pose at a time gives the batch map.

Outside truth: ``ogm.build_map`` on the dataset file written from the same measurements
(the batch mapper), with ``extent`` = the online grid. The stated tolerance is zero:
bit-identical log-odds, echoes and walls."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest

import scenarios
from gwcore.measurement import write_measurements
from gwsim.sensor import Sensor
from ogm import MappingParams, build_map, read_dataset
from ogm.echoes import ECHO_COLUMNS
from ogm.online import OnlineMapper, grid_around

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "explore"))
from explore_cases import small  # noqa: E402


@pytest.fixture(scope="module")
def fixed_path(tmp_path_factory: pytest.TempPathFactory) -> tuple[Sensor, list, Path]:
    s = small()
    sensor = Sensor(s, seed=2)
    ms = [sensor.measure(p) for p in scenarios.robot_poses(s.robot)]
    path = tmp_path_factory.mktemp("online") / "d.h5"
    write_measurements(path, sensor.header, ms)
    return sensor, ms, path


@pytest.mark.parametrize(
    "overrides", [{}, {"model": "cone"}, {"model": "cone", "shadowing": False, "alpha": 0.008}]
)
def test_online_map_equals_batch_map(fixed_path: tuple, overrides: dict) -> None:
    sensor, ms, path = fixed_path
    ds = read_dataset(path)
    p0 = MappingParams.from_dataset(ds, **overrides)
    grid, box = grid_around(0.15, 0.15, 0.7, p0.resolution)
    p = dataclasses.replace(p0, extent=box)
    online = OnlineMapper(p, grid, sensor.header)
    for m in ms:
        online.update(m)
    batch = build_map(ds, p)
    got = online.map
    assert got.grid == batch.grid
    assert np.array_equal(got.log_odds, batch.log_odds)
    for k in ECHO_COLUMNS:
        assert np.array_equal(getattr(got.echoes, k), getattr(batch.echoes, k)), k
    assert got.walls is not None and batch.walls is not None
    assert np.array_equal(got.walls.segments, batch.walls.segments)
    if overrides.get("shadowing") is False:
        # without shadowing nothing needs a later pose: the live grid is the batch map
        # (alpha >= 1.5 cells, so the live bands are not widened)
        assert np.array_equal(online.live, batch.log_odds)
    # the map was learnt: some cells occupied and some free
    assert (batch.log_odds > 0.6).any() and (batch.log_odds < -0.6).any()


def test_map_is_refit_after_each_update(fixed_path: tuple) -> None:
    sensor, ms, _ = fixed_path
    p = MappingParams(resolution=0.004)
    grid, _ = grid_around(0.15, 0.15, 0.7, p.resolution)
    online = OnlineMapper(p, grid, sensor.header)
    online.update(ms[0])
    first = online.map.log_odds.copy()
    online.update(ms[1])
    assert online.count == 2
    assert not np.array_equal(first, online.map.log_odds)
