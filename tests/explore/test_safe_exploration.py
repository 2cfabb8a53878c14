"""Exploration that never touches an edge and drives over a weld.

Outside truth: the plate's geometry (tests/explore/explore_cases.py, ``welded``): a
0.9 x 0.6 m plate crossed by a weld at x = 0.45 m. The crash rule is the session's (the
true position nearer an edge than the footprint); the weld is a real feature of the
plate that a crawler drives over, so the right half is reachable only across it. A
planner without the blind-range rules (standoff, vouched cells) crashes here on seeds 0,
1 and 2: the robot drives into the blind zone of the bottom edge, where the edge's echo
is lost, past the end of the part of the edge it had heard."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from explore_cases import WELD_X, welded

import scenarios
from explore import ExploreParams, SessionParams, explore


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_robot_crosses_the_weld_and_never_touches_an_edge(seed: int) -> None:
    s = welded()
    run = explore(s, seed=seed, params=ExploreParams(budget=80, session=SessionParams(reach=0.8)))
    assert not run.session.crashed, run.session.crash_pose
    assert run.stop.startswith("done"), run.stop
    plate = scenarios.plate_polygon(s.plate)
    true = run.session.true_poses
    gap = np.array([plate.boundary.distance(shapely.Point(x, y)) for x, y in true[:, :2]])
    assert (gap >= run.session.clearance).all(), gap.min()
    # it explored both sides of the weld, so it drove over it
    assert true[:, 0].min() < WELD_X - 0.1 and true[:, 0].max() > WELD_X + 0.1
