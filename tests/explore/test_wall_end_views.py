"""The second phase's goals: views of the walls beyond their open ends.

Outside truth: the construction of the views (explore.planner.Planner.wall_end_plan's
docstring) worked by hand on a free room above a wall from (0.2, 0.3) to (0.6, 0.3) m,
whose left end meets a second wall (a corner) and whose right end is open (the other
walls' open end lies too near the grid's border to be viewed): the first
view is one step beyond the open end, ``clearance + WALL_END_OFFSET`` above the line
(below it the grid is unknown, so not traversable); once a pose has been driven there,
the views within 1.2 steps of it are seen and the next one is two steps farther; a
closed outline leaves no view."""

from __future__ import annotations

import math

import numpy as np
import pytest

from explore.planner import WALL_END_OFFSET, Planner, PlanParams
from ogm.grid import GridSpec

RES = 0.01


def _room() -> tuple[Planner, np.ndarray, np.ndarray]:
    grid = GridSpec((0.0, 0.0), RES, (120, 140))  # 1.4 x 1.2 m
    params = PlanParams(
        clearance=0.17, step=0.05, heading=0.0, arrangements=(0.0, math.pi / 2), beta=0.2,
        unknown_clearance=0.015, footprint=0.057, vouched_radius=0.03,
    )  # fmt: skip
    pl = Planner("frontier", grid, params)
    yy, _ = np.mgrid[0:120, 0:140]
    lo = np.where(yy * RES >= 0.3, -1.5, 0.0).astype(np.float32)  # free above y = 0.3 m
    return pl, lo, lo < -1.0


def test_the_nearest_view_is_one_step_beyond_the_open_end() -> None:
    pl, lo, vouched = _room()
    # the left end meets a wall up to a third one along the top, whose right end lies
    # too near the grid's border for a view
    walls = np.array([[0.2, 0.3, 0.6, 0.3], [0.2, 0.3, 0.2, 1.1], [0.2, 1.1, 1.3, 1.1]])
    pose = np.array([0.5, 0.7, 0.0])
    plan = pl.wall_end_plan(lo, pose, walls, pose[None], vouched)
    assert plan.goal is not None, plan.reason
    want = (0.6 + 0.05, 0.3 + 0.17 + WALL_END_OFFSET)
    assert abs(plan.goal[0] - want[0]) <= RES and abs(plan.goal[1] - want[1]) <= RES
    # driven there: the views within WALL_END_SEEN steps are seen, the next is two
    # steps farther
    visited = np.array([pose, [*plan.goal, 0.0]])
    nxt = pl.wall_end_plan(lo, pose, walls, visited, vouched)
    assert nxt.goal is not None
    assert abs(nxt.goal[0] - (want[0] + 0.10)) <= RES and abs(nxt.goal[1] - want[1]) <= RES


@pytest.mark.parametrize("gap", [0.0, 0.02])
def test_a_closed_outline_leaves_no_view(gap: float) -> None:
    pl, lo, vouched = _room()
    x0, y0, x1, y1 = 0.2, 0.3, 1.2, 1.1
    walls = np.array([[x0, y0, x1, y0], [x1 + gap, y0, x1, y1], [x1, y1, x0, y1],
                      [x0, y1, x0, y0 + gap]])  # fmt: skip
    plan = pl.wall_end_plan(lo, np.array([0.6, 0.7, 0.0]), walls, np.zeros((1, 3)), vouched)
    assert plan.pose is None and plan.reason == "no wall end to view"
