"""The planner's paths pulled taut (string pulling).

Outside truth: plane geometry. In an empty room the taut path from one cell to another
is the straight segment between them (the 8-connected path is 7 % longer); around a
square block it bends only near the block's corners, is no longer than the grid path and
within a few cells of the shortest path in the plane, and every segment stays in the
usable cells (checked by sampling each segment every
millimetre, finer than the planner's half-cell samples)."""

from __future__ import annotations

import math

import numpy as np

from explore._plan_kernel import path_costs
from explore.planner import Planner, PlanParams
from ogm.grid import GridSpec

RES = 0.01


def _planner() -> Planner:
    grid = GridSpec((0.0, 0.0), RES, (100, 100))
    params = PlanParams(clearance=0.05, step=0.05, heading=0.0, arrangements=(0.0,), beta=0.2)
    return Planner("frontier", grid, params)


def _grid_path(
    pl: Planner, usable: np.ndarray, a: tuple[int, int], b: tuple[int, int]
) -> np.ndarray:
    _, prev = path_costs(usable, *a)
    nx = usable.shape[1]
    cells, v = [], b[0] * nx + b[1]
    while v != a[0] * nx + a[1]:
        cells.append(v)
        v = int(prev.flat[v])
    cells.append(v)
    cells.reverse()
    r = np.array([c // nx for c in cells])
    c = np.array([c % nx for c in cells])
    x, y = pl.grid.index_to_world(r, c)
    return np.column_stack([x, y])


def _inside(pl: Planner, pts: np.ndarray, usable: np.ndarray) -> bool:
    for p, q in zip(pts[:-1], pts[1:], strict=True):
        t = np.linspace(0, 1, int(np.hypot(*(q - p)) / 0.001) + 2)
        r, c = pl.grid.world_to_index(p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]))
        if not usable[np.asarray(r, dtype=int), np.asarray(c, dtype=int)].all():
            return False
    return True


def _length(pts: np.ndarray) -> float:
    return float(np.hypot(*np.diff(pts, axis=0).T).sum())


def test_in_an_empty_room_the_taut_path_is_the_segment() -> None:
    pl = _planner()
    usable = np.ones((100, 100), dtype=bool)
    pts = _grid_path(pl, usable, (10, 10), (70, 40))
    taut = pl._taut(pts, usable)
    assert len(taut) == 2
    assert np.allclose(taut[0], pts[0]) and np.allclose(taut[-1], pts[-1])
    # the 8-connected path is 30 sqrt(2) + 30 cells against the segment's sqrt(60^2 + 30^2)
    assert _length(pts) > 1.07 * _length(taut)


def test_around_a_block_it_bends_at_the_corners_and_is_shorter() -> None:
    pl = _planner()
    usable = np.ones((100, 100), dtype=bool)
    usable[30:70, 30:70] = False  # a 0.4 m block in the middle
    pts = _grid_path(pl, usable, (50, 10), (50, 90))
    taut = pl._taut(pts, usable)
    assert _inside(pl, taut, usable)
    assert _length(taut) <= _length(pts)
    # the shortest path in the plane: start, the block's two corners on the side the grid
    # path took, goal; the taut path, through cell centres, is within a few cells of it
    a, b = pts[0], pts[-1]
    side = 0.70 if pts[:, 1].max() > 0.6 else 0.30
    c1, c2 = np.array([0.30, side]), np.array([0.70, side])
    bound = float(np.hypot(*(c1 - a)) + np.hypot(*(c2 - c1)) + np.hypot(*(b - c2)))
    assert bound - 1e-9 <= _length(taut) < bound + 4 * RES * math.sqrt(2)
    assert len(taut) <= 5
