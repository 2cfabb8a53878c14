"""Scores of an occupancy map against the true geometry (docs/evaluation.md).

Cells are classified from the log-odds by :func:`ogm.grid.occupancy_masks`, the rule of
the map's PNG and ROS map (nav2 ``map_saver``'s thresholds, :data:`ogm.grid.OCCUPIED_P`
and :data:`ogm.grid.FREE_P`). Distances are measured on the grid
with Euclidean distance transforms (``scipy.ndimage.distance_transform_edt``), between
cell centres; the true reflectors are rasterised into the cells they pass through, so the
quantisation is at most half a cell (0.5 mm at the paper's 1 mm grid), well inside the
5 mm tolerance.

- precision: occupied cells within ``tolerance`` of any true reflector (boundary or weld)
  / occupied cells.
- recall: samples of the plate boundary (outer, hole, cut), one per grid cell of length,
  that have an occupied cell within ``tolerance`` / boundary samples. Welds are scored
  apart, in ``per_feature["weld"]``.
- f1: 2 P R / (P + R).
- chamfer: mean of the two directed mean distances, occupied -> reflectors (the set of
  precision) and boundary samples -> occupied (the set of recall); hausdorff95: the larger
  of the two directed 95th percentiles. Both in metres here, mm in the JSON.
- coverage: plate cells that are known (occupied or free) / plate cells (plate area
  outside the grid counts as not covered).
- free_accuracy: free cells inside the plate and farther than ``tolerance`` from every
  reflector / free cells.
- per_feature: recall of the samples of each kind (outer, hole, cut, weld); NaN when the
  geometry has no such feature.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ogm.errors import MappingInputError
from ogm.grid import occupancy_masks

from .defaults import DEFAULTS
from .errors import EvalInputError
from .truth import BOUNDARY_KINDS, FEATURE_KINDS, TrueGeometry

__all__ = [
    "Grid",
    "classify",
    "rasterise_segments",
    "sample_segments",
    "polygon_mask",
    "map_scores",
]


@dataclass(frozen=True)
class Grid:
    """Minimal grid geometry: cell (iy, ix) spans ``origin + (ix, iy) * resolution``
    to one resolution more; origin is the lower-left corner of cell (0, 0), m."""

    origin: tuple[float, float]
    resolution: float
    shape: tuple[int, int]

    @classmethod
    def of(cls, grid: Any, shape: tuple[int, int] | None = None) -> Grid:
        """From any object with ``origin``, ``resolution`` (and ``shape``)."""
        sh = tuple(int(v) for v in (shape if shape is not None else grid.shape))
        ox, oy = (float(v) for v in np.asarray(grid.origin, dtype=float).reshape(2))
        return cls((ox, oy), float(grid.resolution), (sh[0], sh[1]))

    def cell_of(self, xy: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """(iy, ix) of the cells containing points (n, 2), m; may lie outside the grid."""
        ix = np.floor((xy[:, 0] - self.origin[0]) / self.resolution).astype(np.intp)
        iy = np.floor((xy[:, 1] - self.origin[1]) / self.resolution).astype(np.intp)
        return iy, ix

    def inside(self, iy: NDArray[np.intp], ix: NDArray[np.intp]) -> NDArray[np.bool_]:
        return (iy >= 0) & (iy < self.shape[0]) & (ix >= 0) & (ix < self.shape[1])

    def centres(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(nx,) x and (ny,) y of cell centres, m."""
        ny, nx = self.shape
        r = self.resolution
        xc = self.origin[0] + (np.arange(nx, dtype=np.float64) + 0.5) * r
        yc = self.origin[1] + (np.arange(ny, dtype=np.float64) + 0.5) * r
        return xc, yc


def classify(
    log_odds: Any, *, occupied_p: float = DEFAULTS.occupied_p, free_p: float = DEFAULTS.free_p
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Occupied (p >= occupied_p) and free (p <= free_p) masks of a log-odds grid
    (:func:`ogm.grid.occupancy_masks`; thresholds out of order raise EvalInputError)."""
    try:
        return occupancy_masks(log_odds, occupied=occupied_p, free=free_p)
    except MappingInputError as e:
        raise EvalInputError(str(e)) from None


def sample_segments(
    segments: NDArray[np.float64], step: float
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """Points along each segment at most ``step`` apart, ends included.

    Returns ``(points (n, 2) m, segment index (n,))``.
    """
    pts: list[NDArray[np.float64]] = []
    idx: list[NDArray[np.intp]] = []
    for j, (x0, y0, x1, y1) in enumerate(np.asarray(segments, dtype=float).reshape(-1, 4)):
        k = max(2, int(np.ceil(np.hypot(x1 - x0, y1 - y0) / step)) + 1)
        t = np.linspace(0.0, 1.0, k)
        pts.append(np.column_stack([x0 + t * (x1 - x0), y0 + t * (y1 - y0)]))
        idx.append(np.full(k, j, dtype=np.intp))
    if not pts:
        return np.zeros((0, 2)), np.zeros(0, dtype=np.intp)
    return np.concatenate(pts), np.concatenate(idx)


def rasterise_segments(segments: NDArray[np.float64], grid: Grid) -> NDArray[np.bool_]:
    """Cells that the segments pass through (sampled at a quarter cell)."""
    mask = np.zeros(grid.shape, dtype=bool)
    pts, _ = sample_segments(segments, grid.resolution / 4.0)
    iy, ix = grid.cell_of(pts)
    ok = grid.inside(iy, ix)
    mask[iy[ok], ix[ok]] = True
    return mask


def polygon_mask(polygon: Any, grid: Grid) -> NDArray[np.bool_]:
    """Cells whose centre lies inside a shapely polygon (with holes), by scanline.

    Even-odd fill of every ring's crossings of each row's centre line; agrees with
    ``shapely.contains_xy`` at the cell centres (tested) and needs no per-cell geometry.
    """
    rings = [np.asarray(polygon.exterior.coords)] + [
        np.asarray(r.coords) for r in polygon.interiors
    ]
    a = np.concatenate([r[:-1] for r in rings])
    b = np.concatenate([r[1:] for r in rings])
    xc, yc = grid.centres()
    mask = np.zeros(grid.shape, dtype=bool)
    lo_y, hi_y = np.minimum(a[:, 1], b[:, 1]), np.maximum(a[:, 1], b[:, 1])
    for iy, y in enumerate(yc):
        e = (lo_y <= y) & (y < hi_y)
        if not e.any():
            continue
        ea, eb = a[e], b[e]
        xs = np.sort(ea[:, 0] + (y - ea[:, 1]) * (eb[:, 0] - ea[:, 0]) / (eb[:, 1] - ea[:, 1]))
        for x0, x1 in zip(xs[0::2], xs[1::2], strict=False):
            i0 = np.searchsorted(xc, x0, side="left")
            i1 = np.searchsorted(xc, x1, side="left")
            mask[iy, i0:i1] = True
    return mask


def _distance_to(mask: NDArray[np.bool_], resolution: float) -> NDArray[np.float64]:
    """Distance (m) from every cell centre to the nearest True cell centre; inf if none."""
    from scipy.ndimage import distance_transform_edt

    if not mask.any():
        return np.full(mask.shape, np.inf)
    return np.asarray(distance_transform_edt(~mask), dtype=float) * resolution


def _sample_distances(
    pts: NDArray[np.float64], grid: Grid, dist_grid: NDArray[np.float64], occ: NDArray[np.bool_]
) -> NDArray[np.float64]:
    """Distance from boundary samples to the nearest occupied cell: the grid's distance
    map in the sample's cell; for samples outside the grid, to the nearest occupied
    cell centre directly."""
    out = np.full(len(pts), np.inf)
    if not len(pts):
        return out
    iy, ix = grid.cell_of(pts)
    ok = grid.inside(iy, ix)
    out[ok] = dist_grid[iy[ok], ix[ok]]
    if (~ok).any() and occ.any():
        from scipy.spatial import cKDTree

        oy, ox = np.nonzero(occ)
        xc, yc = grid.centres()
        tree = cKDTree(np.column_stack([xc[ox], yc[oy]]))
        out[~ok] = tree.query(pts[~ok])[0]
    return out


def _ratio(num: float, den: float) -> float:
    return float(num) / float(den) if den else float("nan")


def map_scores(
    truth: TrueGeometry,
    log_odds: Any,
    grid: Any,
    *,
    tolerance: float = DEFAULTS.map_tolerance,
    occupied_p: float = DEFAULTS.occupied_p,
    free_p: float = DEFAULTS.free_p,
) -> dict[str, Any]:
    """Score a log-odds map against the true geometry.

    Parameters
    ----------
    truth : TrueGeometry
    log_odds : (ny, nx) float, log-odds of occupancy (0 = unknown prior)
    grid : Grid or any object with ``origin`` (m), ``resolution`` (m) and ``shape``
    tolerance : float, m
    occupied_p, free_p : float, probability thresholds

    Returns
    -------
    dict
        ``precision``, ``recall``, ``f1``, ``chamfer_mm``, ``hausdorff95_mm``,
        ``coverage``, ``free_accuracy``, ``per_feature`` (kind -> recall) — the ``map``
        section of the scores JSON; NaN where undefined (e.g. no occupied cell).
    """
    lo = np.asarray(log_odds)
    if lo.ndim != 2:
        raise EvalInputError(f"log_odds must be 2-D (ny, nx); got shape {lo.shape}")
    g = Grid.of(grid, lo.shape)
    if g.resolution <= 0:
        raise EvalInputError(f"grid resolution must be positive (got {g.resolution} m)")
    if tolerance <= 0:
        raise EvalInputError(f"map tolerance must be positive (got {tolerance} m)")
    occ, free = classify(lo, occupied_p=occupied_p, free_p=free_p)
    tol = tolerance + 1e-9
    nan = float("nan")

    d_truth = _distance_to(rasterise_segments(truth.segments, g), g.resolution)
    d_occ_cells = d_truth[occ]
    n_occ = int(occ.sum())
    precision = _ratio(int((d_occ_cells <= tol).sum()), n_occ)

    pts, seg_idx = sample_segments(truth.segments, g.resolution)
    d_occ = _distance_to(occ, g.resolution)
    d_samples = _sample_distances(pts, g, d_occ, occ)
    sample_kind = truth.kind[seg_idx] if len(seg_idx) else np.zeros(0, dtype=str)
    boundary = np.isin(sample_kind, BOUNDARY_KINDS)
    recall = _ratio(int((d_samples[boundary] <= tol).sum()), int(boundary.sum()))
    per_feature = {}
    for k in FEATURE_KINDS:
        s = sample_kind == k
        per_feature[k] = _ratio(int((d_samples[s] <= tol).sum()), int(s.sum()))
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else nan
    if precision == 0 and recall == 0:
        f1 = 0.0

    a = d_occ_cells
    b = d_samples[boundary]
    if a.size and b.size and np.isfinite(a).all() and np.isfinite(b).all():
        chamfer = 0.5 * (float(a.mean()) + float(b.mean()))
        hd95 = max(float(np.percentile(a, 95)), float(np.percentile(b, 95)))
    else:
        chamfer = hd95 = nan

    if truth.plate is not None:
        plate = polygon_mask(truth.plate, g)
        from shapely.geometry import box

        ny, nx = g.shape
        x0, y0 = g.origin
        frame = box(x0, y0, x0 + nx * g.resolution, y0 + ny * g.resolution)
        outside_cells = truth.plate.difference(frame).area / g.resolution**2
        coverage = _ratio(int((plate & (occ | free)).sum()), int(plate.sum()) + outside_cells)
        good_free = free & plate & (d_truth > tol)
    else:
        coverage = nan
        good_free = free & (d_truth > tol)
    free_accuracy = _ratio(int(good_free.sum()), int(free.sum()))
    return {
        "precision": precision,
        "recall": recall,
        "f1": f1,
        "chamfer_mm": chamfer * 1e3,
        "hausdorff95_mm": hd95 * 1e3,
        "coverage": coverage,
        "free_accuracy": free_accuracy,
        "per_feature": per_feature,
    }
