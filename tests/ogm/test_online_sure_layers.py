"""ogm.OnlineMapper's sure layers: the cells vouched for as plate, the opaque reflectors'.

Outside truth: the geometry of the beams (brute force over the grid's cell centres:
each cone a wedge of half-angle beta about its axis from the generator, up to its first
echo) and of the plate (tests/explore/explore_cases.py): one pose in the middle of a
plain 0.6 x 0.4 m plate hears the four edges at normal incidence, 0.3 m ahead and behind
and 0.2 m above and below; on the paper's lab plate the weld's echo is weak (a tenth of
an edge's: a weld reflects a few per cent) and the bottom edge's is not."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import scenarios
from gwsim.sensor import Sensor
from ogm import MappingParams
from ogm.grid import GridSpec, occupancy_masks
from ogm.online import OnlineMapper, grid_around

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "explore"))
from explore_cases import small  # noqa: E402

RES = 0.005


def _mapper(sensor: Sensor, pose: tuple[float, float, float], vouch: float) -> OnlineMapper:
    p = MappingParams(resolution=0.004)
    grid, box = grid_around(pose[0], pose[1], 0.6, p.resolution)
    x0, y0, x1, y1 = grid.extent
    live = GridSpec.covering(x0, y0, x1, y1, RES)
    m = OnlineMapper(p, grid, sensor.header, live_grid=live, vouch_beyond=vouch)
    m.update(sensor.measure(np.array(pose)))
    return m


def _wedges(m: OnlineMapper, vouch: float, shrink: float) -> tuple[np.ndarray, np.ndarray]:
    """Cells surely inside (angle within ``shrink`` beta, 2 cells short of the free
    radius) and possibly inside (within beta plus a cell, up to the first echo) some
    cone with an echo, the first beyond ``vouch``."""
    assert m.params is not None and m.params.beta is not None
    beta, half_alpha = m.params.beta, 0.5 * m.params.alpha
    cones = m._cones[-1]
    g = m.live_grid
    rows, cols = np.mgrid[0 : g.shape[0], 0 : g.shape[1]]
    x, y = g.index_to_world(rows, cols)
    inside = np.zeros(g.shape, dtype=bool)
    maybe = np.zeros(g.shape, dtype=bool)
    for cx, cy, th, z1 in zip(cones.x, cones.y, cones.theta, cones.ranges[:, 0], strict=True):
        if not vouch < z1 < math.inf:
            continue
        r = np.hypot(x - cx, y - cy)
        off = np.abs(np.remainder(np.arctan2(y - cy, x - cx) - th + math.pi, 2 * math.pi) - math.pi)
        inside |= (off <= shrink * beta) & (r >= 2 * RES) & (r <= z1 - half_alpha - 2 * RES)
        maybe |= (off <= beta + RES / np.maximum(r, RES)) & (r <= z1 + RES)
    return inside, maybe


@pytest.mark.parametrize("vouch", [0.15, 0.25])
def test_vouched_cells_are_the_echo_bounded_wedges(vouch: float) -> None:
    sensor = Sensor(small(), seed=0)
    m = _mapper(sensor, (0.3, 0.2, 0.0), vouch)
    first = m._cones[-1].ranges[:, 0]
    # the four edges: 0.3 m ahead and behind, 0.2 m above and below (within 5 mm)
    for th, d in [(0.0, 0.3), (math.pi, 0.3), (0.5 * math.pi, 0.2), (-0.5 * math.pi, 0.2)]:
        off = np.remainder(m._cones[-1].theta - th + math.pi, 2 * math.pi) - math.pi
        k = int(np.argmin(np.abs(off)))
        assert abs(first[k] - d) < 0.005, (th, first[k])
    inside, maybe = _wedges(m, vouch, 0.5)
    got = m.vouched
    assert got[inside].all()
    assert not got[~maybe].any()
    # the 0.2 m echoes vouch only while they lie beyond the blind range
    up = m.live_grid.world_to_index(0.3, 0.3)
    assert bool(got[int(up[0]), int(up[1])]) == (vouch < 0.2)


def test_opaque_cells_hold_the_edge_and_not_the_weld() -> None:
    sensor = Sensor(scenarios.load("paper-lab-plate-v1"), seed=0)
    # 0.16 m left of the weld (x = 1 m), 0.3 m above the bottom edge: both heard at
    # normal incidence; the weld's echo (at 0.186 m, its far side) is 0.1 of an edge's
    x0 = 1.0 - 0.16
    m = _mapper(sensor, (x0, 0.3, 0.0), 0.15)
    g = m.live_grid
    rows, cols = np.mgrid[0 : g.shape[0], 0 : g.shape[1]]
    x, y = g.index_to_world(rows, cols)
    near_weld = (np.abs(x - 1.02) < 0.02) & (np.abs(y - 0.3) < 0.02)
    near_edge = (np.abs(y) < 0.01) & (np.abs(x - x0) < 0.02)
    occ, _ = occupancy_masks(m.live)
    assert occ[near_weld].any()  # the weld echoes: the live map has it occupied
    assert not m.opaque[near_weld].any()  # but it is no obstacle
    assert m.opaque[near_edge].any()
