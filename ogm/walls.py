"""Vector walls: straight segments fitted to a map's occupied cells (docs/mapping.md, 5a).

A map's occupied cells (:func:`ogm.grid.occupancy_masks`, the rule of the PNG) are
points at the cell centres. Walls are extracted one at a time by a Hough transform
(R. O. Duda and P. E. Hart, "Use of the Hough transformation to detect lines and curves
in pictures", Comm. ACM 15, 1972) with refinement, as in the line-extraction step of
2D range-sensor mapping (V. Nguyen et al., "A comparison of line extraction algorithms
using 2D range data for indoor mobile robotics", Autonomous Robots 23, 2007):

1. vote every point into lines ``rho = x cos(theta) + y sin(theta)``, theta in
   ``[0, pi)`` at :attr:`WallFit.angle_step`, rho in bins of :attr:`WallFit.band`;
2. take the line with most votes; its inliers are the points within ``band / 2`` of it;
   refit it by total least squares (principal axis of the inliers), twice;
3. cut the inliers along the line where consecutive ones are more than ``max_gap``
   apart; every run at least ``min_length`` long with at least ``min_cells`` cells is a
   wall (endpoints: the extreme projections; ``support``: its cells; ``residual``: RMS
   distance of its cells to it, m);
4. remove the points within ``band`` of the line (twice the inlier band: a wall's
   occupied band is thicker than that, and one wall should give one segment; so walls
   closer than ``band`` merge) with their votes, and repeat until no line has
   ``min_cells`` votes or ``max_walls`` are found.

Deterministic: ties go to the first angle and rho bin. The fit reads the map alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gwcore.map_file import WALL_DTYPES

from .grid import GridSpec, occupancy_masks

__all__ = ["WallFit", "Walls", "fit_points", "fit_walls", "fit_memory"]

#: Points and angles voted per block (bounds the Hough temporaries).
POINT_BLOCK = 65536
ANGLE_BLOCK = 32
#: Bytes of those temporaries: a float64 rho, an int64 bin and an int64 flat index per
#: (point, angle) of a block, and the bincount of the accumulator's size.
HOUGH_BLOCK_BYTES = POINT_BLOCK * ANGLE_BLOCK * 24
#: Bytes per grid cell the fit holds at most (every cell occupied): the occupied mask,
#: the cell centres twice (world and local, float64 x, y) and the alive flag.
FIT_CELL_BYTES = 1 + 16 + 16 + 1


@dataclass(frozen=True)
class WallFit:
    """Parameters of :func:`fit_walls` (SI: m, rad).

    Attributes
    ----------
    band : float
        Width of a wall's inlier band and of the rho bins, m (default 4 mm: the cells
        of a 1 mm map within 2 mm either side, inside the 5 mm score tolerance).
    angle_step : float
        Hough angle step, rad (0.5 deg).
    max_gap : float
        Largest gap between consecutive inliers inside one wall, m.
    min_length : float
        Shortest wall kept, m.
    min_cells : int
        Fewest supporting cells of a wall (and of a Hough peak worth refining).
    max_walls : int
        Most walls extracted.
    """

    band: float = 0.004
    angle_step: float = math.radians(0.5)
    max_gap: float = 0.015
    min_length: float = 0.03
    min_cells: int = 20
    max_walls: int = 200


@dataclass(frozen=True)
class Walls:
    """Wall segments, one row each (m): ``x0, y0, x1, y1``; ``support`` (cells fitted,
    or, from the wall model, echoes); ``residual`` (RMS distance of the supporting cells,
    or the echoes' RMS tangent residual, m)."""

    x0: NDArray[np.float64]
    y0: NDArray[np.float64]
    x1: NDArray[np.float64]
    y1: NDArray[np.float64]
    support: NDArray[np.int32]
    residual: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.x0)

    @property
    def segments(self) -> NDArray[np.float64]:
        """(n, 4) ``x0, y0, x1, y1``, m."""
        return np.column_stack([self.x0, self.y0, self.x1, self.y1]).reshape(-1, 4)

    def columns(self) -> dict[str, NDArray[np.generic]]:
        """Column name -> array, in the map file's order (:data:`gwcore.map_file.WALL_DTYPES`)."""
        return {k: np.asarray(getattr(self, k), dtype=dt) for k, dt in WALL_DTYPES.items()}

    @classmethod
    def from_columns(cls, cols: dict[str, NDArray[np.generic]]) -> Walls:
        """From :meth:`columns` (as read from a map file)."""
        return cls(**{k: np.asarray(cols[k], dtype=dt) for k, dt in WALL_DTYPES.items()})

    @classmethod
    def from_segments(
        cls, segments: NDArray[np.float64], support: list[int], residual: list[float]
    ) -> Walls:
        """From (n, 4) segments ``x0, y0, x1, y1`` (m) and each one's support and residual."""
        seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        return cls(
            x0=seg[:, 0].copy(), y0=seg[:, 1].copy(), x1=seg[:, 2].copy(), y1=seg[:, 3].copy(),
            support=np.asarray(support, dtype=np.int32),
            residual=np.asarray(residual, dtype=np.float64),
        )  # fmt: skip

    @classmethod
    def empty(cls) -> Walls:
        """No walls."""
        return cls.from_columns({k: np.zeros(0, dtype=dt) for k, dt in WALL_DTYPES.items()})


def _tls(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Centroid and unit direction of the total-least-squares line through points ``p``."""
    c = p.mean(axis=0)
    q = p - c
    cov = q.T @ q
    w, v = np.linalg.eigh(cov)
    d = v[:, int(np.argmax(w))]
    if d[0] < 0 or (d[0] == 0 and d[1] < 0):  # a canonical sign: deterministic endpoints
        d = -d
    return c, d


class _Hough:
    """Vote accumulator over (theta, rho) that points can leave."""

    def __init__(self, pts: NDArray[np.float64], fit: WallFit) -> None:
        self.theta = np.arange(0.0, math.pi, fit.angle_step)
        self.cos, self.sin = np.cos(self.theta), np.sin(self.theta)
        reach = float(np.max(np.hypot(pts[:, 0], pts[:, 1]), initial=0.0))
        self.rho0 = -reach - fit.band
        self.n_rho = int(math.ceil(2.0 * (reach + fit.band) / fit.band)) + 1
        self.band = fit.band
        self.votes = np.zeros(len(self.theta) * self.n_rho, dtype=np.int64)
        self._add(pts, +1)

    def _bins(self, pts: NDArray[np.float64], sl: slice) -> NDArray[np.int64]:
        """rho bin of each point at the angles ``sl`` (points x angles)."""
        rho = pts[:, :1] * self.cos[None, sl] + pts[:, 1:2] * self.sin[None, sl]
        return np.floor((rho - self.rho0) / self.band).astype(np.int64)

    def _add(self, pts: NDArray[np.float64], sign: int) -> None:
        # blocks of points and of angles bound the temporaries (HOUGH_BLOCK_BYTES)
        for p0 in range(0, len(pts), POINT_BLOCK):
            block = pts[p0 : p0 + POINT_BLOCK]
            for lo in range(0, len(self.theta), ANGLE_BLOCK):
                sl = slice(lo, lo + ANGLE_BLOCK)
                ir = self._bins(block, sl)
                flat = (np.arange(lo, lo + ir.shape[1])[None, :] * self.n_rho + ir).ravel()
                if sign > 0:
                    self.votes += np.bincount(flat, minlength=self.votes.size)
                else:  # few points leave at a time: no full-size temporaries
                    np.subtract.at(self.votes, flat, 1)

    def members(self, pts: NDArray[np.float64], it: int, ir: int) -> NDArray[np.bool_]:
        """Which points voted for bin (``it``, ``ir``) (the same arithmetic as the vote)."""
        return np.asarray(self._bins(pts, slice(it, it + 1))[:, 0] == ir)

    def remove(self, pts: NDArray[np.float64]) -> None:
        self._add(pts, -1)

    def peak(self) -> tuple[int, int, int]:
        """Votes and (angle, rho) bin indices of the strongest line."""
        i = int(np.argmax(self.votes))
        it, ir = divmod(i, self.n_rho)
        return int(self.votes[i]), it, ir

    def line(self, it: int, ir: int) -> tuple[NDArray[np.float64], float]:
        """Unit normal and rho (bin centre) of bin (``it``, ``ir``)."""
        return np.array([self.cos[it], self.sin[it]]), self.rho0 + (ir + 0.5) * self.band


def _runs(t: NDArray[np.float64], max_gap: float) -> list[NDArray[np.intp]]:
    """Indices of ``t`` (positions along a line) split where consecutive sorted values are
    more than ``max_gap`` apart."""
    order = np.argsort(t, kind="stable")
    cut = np.flatnonzero(np.diff(t[order]) > max_gap) + 1
    return list(np.split(order, cut))


def fit_points(pts: NDArray[np.float64], fit: WallFit = WallFit()) -> Walls:
    """Walls through the points ``pts`` (n, 2), m (see the module docstring)."""
    pts = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
    rows: list[tuple[float, float, float, float, int, float]] = []
    if len(pts) < fit.min_cells:
        return Walls.empty()
    origin = pts.mean(axis=0)  # Hough about the centroid keeps rho small
    local = pts - origin
    alive = np.ones(len(local), dtype=bool)
    hough = _Hough(local, fit)
    half = fit.band / 2.0
    while len(rows) < fit.max_walls:
        votes, it, ir = hough.peak()
        if votes < fit.min_cells:
            break
        idx = np.flatnonzero(alive)
        voters = idx[hough.members(local[idx], it, ir)]  # the peak's own points
        normal, rho = hough.line(it, ir)
        inl = idx[np.abs(local[idx] @ normal - rho) <= half]
        for _ in range(2):  # refine by total least squares
            if len(inl) < 2:
                break
            c, d = _tls(local[inl])
            refit_normal = np.array([-d[1], d[0]])
            refit_rho = float(c @ refit_normal)
            refit = idx[np.abs(local[idx] @ refit_normal - refit_rho) <= half]
            if len(refit) < 2:  # keep the last line that holds points
                break
            normal, rho, inl = refit_normal, refit_rho, refit
        if len(inl) == 0:
            inl = voters
        direction = np.array([normal[1], -normal[0]])
        along = local[inl] @ direction
        for run in _runs(along, fit.max_gap):
            if len(run) < fit.min_cells:
                continue
            p = local[inl[run]]
            c, d = _tls(p)
            t = (p - c) @ d
            if float(t.max() - t.min()) < fit.min_length:
                continue
            a, b = c + t.min() * d + origin, c + t.max() * d + origin
            resid = float(np.sqrt(np.mean(((p - c) @ np.array([-d[1], d[0]])) ** 2)))
            rows.append((float(a[0]), float(a[1]), float(b[0]), float(b[1]), len(run), resid))
        # the line's neighbourhood leaves with it (twice the band: the occupied band of a
        # wall is thicker than the inlier band), so a thick wall gives one segment
        # the peak's voters always leave, so every pass lowers the peak and the loop ends
        gone = idx[np.abs(local[idx] @ normal - rho) <= fit.band]
        gone = np.union1d(np.union1d(gone, inl), voters)
        alive[gone] = False
        hough.remove(local[gone])
    if not rows:
        return Walls.empty()
    arr = np.asarray(rows, dtype=np.float64)
    return Walls(
        x0=arr[:, 0],
        y0=arr[:, 1],
        x1=arr[:, 2],
        y1=arr[:, 3],
        support=arr[:, 4].astype(np.int32),
        residual=arr[:, 5],
    )


def fit_walls(log_odds: NDArray[np.floating], grid: GridSpec, fit: WallFit = WallFit()) -> Walls:
    """Walls through the occupied cells of a map (cell centres; :func:`fit_points`)."""
    occupied, _ = occupancy_masks(log_odds)
    iy, ix = np.nonzero(occupied)
    x0, y0 = grid.origin
    pts = np.column_stack([x0 + (ix + 0.5) * grid.resolution, y0 + (iy + 0.5) * grid.resolution])
    return fit_points(pts, fit)


def fit_memory(cells: float, width: float, height: float, fit: WallFit = WallFit()) -> int:
    """Bytes :func:`fit_walls` holds at most on a grid of ``cells`` cells spanning
    ``width`` x ``height`` m: the per-cell arrays (:data:`FIT_CELL_BYTES`, as if every
    cell were occupied), the vote accumulator twice (it and one bincount) and the
    block temporaries."""
    n_theta = math.ceil(math.pi / fit.angle_step)
    n_rho = 2.0 * (math.hypot(width, height) + fit.band) / fit.band + 1.0
    return int(cells * FIT_CELL_BYTES + 2 * n_theta * n_rho * 8 + HOUGH_BLOCK_BYTES)
