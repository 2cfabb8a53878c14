"""Frontier exploration on a plate with a pocket the robot cannot enter.

Outside truth: the plate's geometry (tests/explore/explore_cases.py): the neck to the
pocket is 6 cm wide, narrower than the footprint, so every path into it is blocked; the
true poses must stay on the plate (no crash) and the run must end by itself with
frontier left at the neck or in the pocket (above the main plate's top edge, y >= 0.35
m, between the pocket's sides), reported as not reachable. The beams that look through
the neck are wider than it: the edges beside it echo first, so the pocket itself stays
unknown and its frontier is the neck's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely
from explore_cases import POCKET, pocket

import scenarios
from eval.scores import score_file
from explore import ExploreParams, SessionParams, explore, write_run
from gwcore.dataset_file import read_dataset


def test_planner_stops_and_reports_the_pocket(tmp_path: Path) -> None:
    s = pocket()
    params = ExploreParams(
        planner="frontier", budget=60, session=SessionParams(reach=0.8, plan_resolution=0.01)
    )
    run = explore(s, seed=0, params=params)
    assert not run.session.crashed
    assert run.stop.startswith("done"), run.stop
    plate = scenarios.plate_polygon(s.plate)
    true = run.session.true_poses
    assert shapely.contains_xy(plate, true[:, 0], true[:, 1]).all()
    x0, _, x1, y1 = POCKET
    in_pocket = [
        f for f in run.frontiers if x0 <= f.x <= x1 and 0.35 <= f.y <= y1 and not f.reachable
    ]
    assert in_pocket, run.frontiers
    # the robot never entered the pocket
    assert (true[:, 1] < 0.4).all()
    files = write_run(run, tmp_path)
    ds = read_dataset(files["data"])
    assert np.array_equal(ds.pose, run.session.poses)
    scores = score_file(files["map"]).scores
    assert 0 < scores["map"]["coverage"] <= 1
