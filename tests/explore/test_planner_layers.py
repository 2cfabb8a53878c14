"""The planner's cell layers, computed in the box about the known cells, equal the same
rules evaluated over the whole grid.

Outside truth: brute force, the rules of :meth:`explore.planner.Planner.layers` written
out on the full grid with SciPy's exact Euclidean distance transform (no box), on random
maps with every kind of cell (obstacles, a weld-like occupied band, free sweeps, unknown,
vouched cells and a driven footprint)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from explore.planner import FREE_LOG_ODDS, Planner, PlanParams
from ogm.grid import GridSpec, occupancy_masks


def _maps(seed: int, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    ny, nx = shape
    lo = np.zeros(shape, dtype=np.float32)
    yy, xx = np.mgrid[0:ny, 0:nx]
    # a free room in the middle of an unknown grid, with blobs of unknown and occupied
    lo[(yy > 30) & (yy < ny - 25) & (xx > 20) & (xx < nx - 35)] = -1.5
    for _ in range(12):
        cy, cx, r = rng.integers(0, ny), rng.integers(0, nx), rng.integers(2, 9)
        lo[(yy - cy) ** 2 + (xx - cx) ** 2 < r * r] = rng.choice([0.0, 2.0, -0.3])
    lo[:, nx // 2] = 1.0  # an occupied band (a weld when not an obstacle)
    vouched = ndimage.binary_erosion(lo < -1.0, iterations=2) | (rng.random(shape) < 0.02)
    obstacles = (lo >= 2.0) | ((yy == 30) & (xx > 20))
    return lo, vouched, obstacles


def _reference(pl: Planner, lo: np.ndarray, vouched: np.ndarray, obstacles: np.ndarray) -> dict:
    P, res = pl.params, pl.grid.resolution
    occ_map, _ = occupancy_masks(lo)
    occ = obstacles.copy()
    known = ((lo <= FREE_LOG_ODDS) | pl.swath | (occ_map & ~obstacles)) & ~occ
    unknown = ~occ & ~known

    def dist(cells: np.ndarray) -> np.ndarray:
        if not cells.any():
            return np.full(cells.shape, np.inf)
        return ndimage.distance_transform_edt(~cells) * res

    ny, nx = lo.shape
    yy, xx = np.mgrid[0:ny, 0:nx]
    border = (np.minimum(np.minimum(yy, ny - 1 - yy), np.minimum(xx, nx - 1 - xx)) + 0.5) * res
    d_unk = dist(unknown)
    trav = known & (dist(occ) >= P.clearance) & (d_unk >= P.keep_from_unknown)
    trav &= border >= P.clearance
    trav &= dist(~(vouched | pl.swath)) >= P.vouched_radius
    pu = np.pad(unknown, 1)
    near = pu[:-2, 1:-1] | pu[2:, 1:-1] | pu[1:-1, :-2] | pu[1:-1, 2:]
    zone = trav if P.candidates_anywhere else trav & (d_unk <= P.keep_from_unknown + 2 * res)
    return {"occupied": occ, "known_free": known, "unknown": unknown, "traversable": trav,
            "frontier": known & near, "candidate_zone": zone}  # fmt: skip


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("anywhere", [True, False])
def test_layers_in_the_box_equal_the_full_grid_rules(seed: int, anywhere: bool) -> None:
    grid = GridSpec((0.0, 0.0), 0.01, (140, 190))
    params = PlanParams(
        clearance=0.17, step=0.05, heading=0.0, arrangements=(0.0, math.pi / 4), beta=0.2,
        unknown_clearance=0.015, footprint=0.057, vouched_radius=0.03, start_radius=0.15,
        candidates_anywhere=anywhere,
    )  # fmt: skip
    pl = Planner("frontier", grid, params)
    pl.visit(np.array([0.8, 0.7, 0.0]))
    pl.visit(np.array([0.9, 0.7, 0.0]))
    lo, vouched, obstacles = _maps(seed, grid.shape)
    got = pl.layers(lo, None, vouched, obstacles)
    want = _reference(pl, lo, vouched, obstacles)
    assert want["traversable"].any() and want["frontier"].any()
    for k, v in want.items():
        assert np.array_equal(got[k], v), k
