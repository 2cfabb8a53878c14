"""Scores of an occupancy map against the true geometry (docs/evaluation.md).

Cells are classified from the log-odds by :func:`ogm.grid.occupancy_masks`, the rule of
the map's PNG and ROS map (nav2 ``map_saver``'s thresholds, :data:`ogm.grid.OCCUPIED_P`
and :data:`ogm.grid.FREE_P`). Distances are measured on the grid between cell centres,
the values of a Euclidean distance transform (``scipy.ndimage.distance_transform_edt``)
read only where they are needed (:func:`_distance_at`, :func:`_within`); the true
reflectors are rasterised into the cells they pass through, so the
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
from ogm.grid import cell_box, occupancy_masks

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


def _distance_at(
    mask: NDArray[np.bool_], rows: NDArray[np.intp], cols: NDArray[np.intp], resolution: float
) -> NDArray[np.float64]:
    """Distance (m) from the centres of the grid cells ``(rows, cols)`` to the nearest
    True cell centre of ``mask``; inf if it has none. The distance transform of the
    whole grid read at those cells, transformed only in the box of the True cells and
    those cells (every True cell lies in it, so the values are the same, float for
    float): an explored plate's map is mostly unknown cells far from both."""
    from scipy.ndimage import distance_transform_edt

    out = np.full(len(rows), np.inf)
    ty, tx = np.nonzero(mask)
    if not len(rows) or not ty.size:
        return out
    box = cell_box(np.concatenate([ty, rows]), np.concatenate([tx, cols]), 0, mask.shape)
    d = np.asarray(distance_transform_edt(~mask[box]), dtype=float)
    return d[rows - box[0].start, cols - box[1].start] * resolution


def _within(mask: NDArray[np.bool_], distance: float, resolution: float) -> NDArray[np.bool_]:
    """Cells whose centre lies within ``distance`` m of a True cell centre of ``mask``
    (the distance transform's ``<= distance``), transformed only in the box of the True
    cells grown by more than ``distance``: no cell outside it is that near."""
    from scipy.ndimage import distance_transform_edt

    near = np.zeros(mask.shape, dtype=bool)
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if not rows.size:
        return near
    box = cell_box(rows, cols, int(np.ceil(distance / resolution)) + 1, mask.shape)
    near[box] = np.asarray(distance_transform_edt(~mask[box]), dtype=float) * resolution <= distance
    return near


def _sample_distances(
    pts: NDArray[np.float64], grid: Grid, occ: NDArray[np.bool_]
) -> NDArray[np.float64]:
    """Distance from boundary samples to the nearest occupied cell centre: from the
    centre of the sample's cell (:func:`_distance_at`); for samples outside the grid,
    from the sample itself (a k-d tree of the occupied cells)."""
    out = np.full(len(pts), np.inf)
    if not len(pts):
        return out
    iy, ix = grid.cell_of(pts)
    ok = grid.inside(iy, ix)
    out[ok] = _distance_at(occ, iy[ok], ix[ok], grid.resolution)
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

    reflectors = rasterise_segments(truth.segments, g)
    occ_rows, occ_cols = np.nonzero(occ)
    d_occ_cells = _distance_at(reflectors, occ_rows, occ_cols, g.resolution)
    n_occ = int(occ.sum())
    precision = _ratio(int((d_occ_cells <= tol).sum()), n_occ)

    pts, seg_idx = sample_segments(truth.segments, g.resolution)
    d_samples = _sample_distances(pts, g, occ)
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

    far = ~_within(reflectors, tol, g.resolution)  # free cells here are right
    if truth.plate is not None:
        plate = polygon_mask(truth.plate, g)
        from shapely.geometry import box

        ny, nx = g.shape
        x0, y0 = g.origin
        frame = box(x0, y0, x0 + nx * g.resolution, y0 + ny * g.resolution)
        outside_cells = truth.plate.difference(frame).area / g.resolution**2
        coverage = _ratio(int((plate & (occ | free)).sum()), int(plate.sum()) + outside_cells)
        good_free = free & plate & far
    else:
        coverage = nan
        good_free = free & far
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
