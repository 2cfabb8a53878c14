"""Map scores on hand-made maps with known answers.

Outside truth: a map that marks exactly the cells the true reflectors pass through has
precision = recall = 1 and zero Chamfer distance; a straight wall shifted by k whole cells
along its normal is k cells from the truth everywhere, so Chamfer = Hausdorff95 = k cells.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from eval.errors import EvalInputError
from eval.map_scores import Grid, classify, map_scores, polygon_mask, rasterise_segments
from eval.truth import truth_from_segments

RES = 0.001
OCC, FREE = 3.0, -3.0  # log-odds: p = 0.95 and 0.05


def plate_truth():
    """0.2 x 0.1 m plate with a 40 x 20 mm hole, in a grid with a 10 mm margin."""
    outline = [(0, 0), (0.2, 0), (0.2, 0.1), (0, 0.1)]
    hole = [(0.08, 0.04), (0.12, 0.04), (0.12, 0.06), (0.08, 0.06)]
    seg = [(*outline[i], *outline[(i + 1) % 4]) for i in range(4)]
    ring = hole[::-1]
    seg += [(*ring[i], *ring[(i + 1) % 4]) for i in range(4)]
    kind = ["outer", "outer", "cut", "outer"] + ["hole"] * 4
    truth = truth_from_segments(seg, kind, plate=Polygon(outline, [hole]))
    grid = Grid((-0.01, -0.01), RES, (120, 220))
    return truth, grid


def perfect_map(truth, grid):
    occ = rasterise_segments(truth.segments, grid)
    lo = np.zeros(grid.shape, dtype=np.float32)
    lo[polygon_mask(truth.plate, grid)] = FREE
    lo[occ] = OCC
    return lo


def test_perfect_map():
    truth, grid = plate_truth()
    s = map_scores(truth, perfect_map(truth, grid), grid)
    assert s["precision"] == 1.0 and s["recall"] == 1.0 and s["f1"] == 1.0
    assert s["chamfer_mm"] == 0.0 and s["hausdorff95_mm"] == 0.0
    assert s["coverage"] == pytest.approx(1.0)
    assert s["per_feature"]["outer"] == 1.0
    assert s["per_feature"]["hole"] == 1.0 and s["per_feature"]["cut"] == 1.0
    assert math.isnan(s["per_feature"]["weld"])
    # free cells next to the walls (within 5 mm) are counted as wrong
    plate = polygon_mask(truth.plate, grid)
    assert 0.5 < s["free_accuracy"] < 1.0
    lo = perfect_map(truth, grid)
    from scipy.ndimage import distance_transform_edt

    near = distance_transform_edt(~rasterise_segments(truth.segments, grid)) * RES <= 0.005
    lo[plate & near & (lo < 0)] = 0.0  # unknown near the walls
    s = map_scores(truth, lo, grid)
    assert s["free_accuracy"] == 1.0
    assert s["coverage"] < 1.0


def test_missing_hole_lowers_recall_and_hole_recall():
    truth, grid = plate_truth()
    lo = perfect_map(truth, grid)
    hole_cells = rasterise_segments(truth.segments[truth.select(["hole"])], grid)
    lo[hole_cells] = FREE
    s = map_scores(truth, lo, grid)
    assert s["precision"] == 1.0
    assert s["per_feature"]["hole"] == 0.0
    assert s["per_feature"]["outer"] == 1.0
    n_hole = 2 * (0.04 + 0.02) / RES  # boundary lengths in cells = samples (approx.)
    n_outer = 2 * (0.2 + 0.1) / RES
    assert s["recall"] == pytest.approx(n_outer / (n_outer + n_hole), rel=0.02)


@pytest.mark.parametrize("k", [1, 3, 7])
def test_shifted_wall_chamfer_is_k_cells(k):
    truth = truth_from_segments([(0.0505, 0.0001, 0.0505, 0.0999)], ["outer"])
    grid = Grid((0.0, 0.0), RES, (100, 100))
    lo = np.zeros(grid.shape)
    lo[:, 50 + k] = OCC
    s = map_scores(truth, lo, grid)
    assert s["chamfer_mm"] == pytest.approx(k)
    assert s["hausdorff95_mm"] == pytest.approx(k)
    expect = 1.0 if k <= 5 else 0.0
    assert s["precision"] == expect and s["recall"] == expect
    assert math.isnan(s["coverage"])  # no plate polygon


def test_weld_is_not_in_boundary_recall_but_in_precision():
    truth = truth_from_segments(
        [(0.0105, 0.0001, 0.0105, 0.0999), (0.0805, 0.0001, 0.0805, 0.0999)], ["outer", "weld"]
    )
    grid = Grid((0.0, 0.0), RES, (100, 100))
    lo = np.zeros(grid.shape)
    lo[:, 10] = OCC  # the edge only
    s = map_scores(truth, lo, grid)
    assert s["recall"] == 1.0 and s["per_feature"]["weld"] == 0.0
    lo[:, 80] = OCC  # the weld too: precision stays 1 (welds are true reflectors)
    s = map_scores(truth, lo, grid)
    assert s["precision"] == 1.0 and s["per_feature"]["weld"] == 1.0
    lo[:, 45] = OCC  # a phantom wall halves precision
    s = map_scores(truth, lo, grid)
    assert s["precision"] == pytest.approx(2 / 3)
    assert s["f1"] == pytest.approx(2 * (2 / 3) / (2 / 3 + 1))


def test_empty_map_is_undefined_not_perfect():
    truth, grid = plate_truth()
    s = map_scores(truth, np.zeros(grid.shape), grid)
    assert math.isnan(s["precision"]) and s["recall"] == 0.0
    assert math.isnan(s["chamfer_mm"]) and s["coverage"] == 0.0


def test_grid_smaller_than_plate_loses_coverage():
    truth, _ = plate_truth()
    grid = Grid((0.0, 0.0), RES, (100, 100))  # covers x 0..0.1 of the 0.2 m plate
    lo = np.full(grid.shape, FREE)
    s = map_scores(truth, lo, grid)
    assert s["coverage"] == pytest.approx(0.5, abs=0.01)


def test_classify_thresholds_nav2():
    p = np.array([0.64, 0.65, 0.5, 0.25, 0.26])
    occ, free = classify(np.log(p / (1 - p)))
    assert occ.tolist() == [False, True, False, False, False]
    assert free.tolist() == [False, False, False, True, False]
    with pytest.raises(EvalInputError):
        classify(np.zeros(3), occupied_p=0.2, free_p=0.3)


def test_polygon_mask_matches_shapely_contains():
    """Scanline fill (fast) against shapely.contains_xy at every cell centre (slow)."""
    poly = Polygon(
        [(0.0, 0.0), (1.2, 0.0), (1.2, 0.7), (0.9, 1.0), (0.0, 1.0)],
        [[(0.5, 0.55), (0.7, 0.55), (0.7, 0.75), (0.5, 0.75)]],
    )
    grid = Grid((-0.0123, -0.0456), 0.007, (160, 190))
    xc, yc = grid.centres()
    xx, yy = np.meshgrid(xc, yc)
    ref = shapely.contains_xy(poly, xx, yy)
    np.testing.assert_array_equal(polygon_mask(poly, grid), ref)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_distances_read_where_needed_equal_the_whole_transform(seed):
    """eval.map_scores transforms only the box that holds what it reads; the outside
    truth is scipy's distance transform of the whole grid, which must come out float
    for float the same at the cells read, and for the cells within a distance."""
    from scipy.ndimage import distance_transform_edt

    from eval.map_scores import _distance_at, _within

    rng = np.random.default_rng(seed)
    mask = np.zeros((300, 400), dtype=bool)
    r0, c0 = rng.integers(0, 200, size=2)
    mask[r0 : r0 + 60, c0 : c0 + 90] = rng.random((60, 90)) < 0.01  # a cluster
    mask[rng.integers(0, 300), rng.integers(0, 400)] = True  # and a far stray cell
    whole = distance_transform_edt(~mask) * 0.001
    rows, cols = rng.integers(0, 300, size=500), rng.integers(0, 400, size=500)
    np.testing.assert_array_equal(_distance_at(mask, rows, cols, 0.001), whole[rows, cols])
    for d in (0.0015, 0.005, 0.02):
        np.testing.assert_array_equal(_within(mask, d, 0.001), whole <= d)
    empty = np.zeros_like(mask)
    assert np.isinf(_distance_at(empty, rows, cols, 0.001)).all()
    assert not _within(empty, 0.005, 0.001).any()
