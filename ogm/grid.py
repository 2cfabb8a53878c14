"""The grid convention (docs/design.md, "Frames and the grid") and the log-odds update
(paper Algorithm 1).

World frame x right, y up, metres. Grid arrays are indexed ``(row, col) = (iy, ix)``;
``origin`` is the world position of the lower-left corner of cell (0, 0); cell (iy, ix)
covers ``[x0 + ix * res, x0 + (ix + 1) * res) x [y0 + iy * res, y0 + (iy + 1) * res)`` and
its centre is at ``x0 + (ix + 0.5) * res``. Row 0 is the *bottom* row (image formats that
put row 0 at the top flip on output, see :mod:`ogm.rosmap` and :mod:`ogm.plots`).

A cell is *occupied* when its probability of occupancy is at least :data:`OCCUPIED_P`,
*free* when it is at most :data:`FREE_P`, *unknown* in between (:func:`classify`); the
PNG, the ROS map and the map scores of :mod:`eval` all use this one rule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import MappingInputError

__all__ = [
    "FREE_P",
    "OCCUPIED_P",
    "GridSpec",
    "cell_box",
    "classify",
    "log_odds_of",
    "occupancy_masks",
    "probability",
    "update_log_odds",
]

#: A cell is occupied when its probability is at least this: 0.65, the default
#: ``occupied_thresh`` of nav2 ``map_saver``, so the scores agree with what a ROS user sees
#: in the saved trinary map.
OCCUPIED_P = 0.65
#: A cell is free when its probability is at most this: 0.25, nav2's ``free_thresh``.
FREE_P = 0.25
#: Slack of the comparison in log-odds: a cell that lies on a threshold counts, whatever
#: the float32 rounding of the stored log-odds (half a float32 step is at most 6e-8 near
#: either threshold).
_LOG_ODDS_SLACK = 1e-7


@dataclass(frozen=True)
class GridSpec:
    """A regular 2D grid.

    Attributes
    ----------
    origin : (float, float)
        m, world (x, y) of the lower-left corner of cell (0, 0).
    resolution : float
        m, cell size.
    shape : (int, int)
        (ny, nx) cells.
    """

    origin: tuple[float, float]
    resolution: float
    shape: tuple[int, int]

    def __post_init__(self) -> None:
        if not self.resolution > 0:
            raise MappingInputError(f"grid resolution {self.resolution!r} m must be positive")
        if len(self.shape) != 2 or min(self.shape) < 1:
            raise MappingInputError(f"grid shape {self.shape!r} must be (ny >= 1, nx >= 1)")
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))
        object.__setattr__(self, "shape", (int(self.shape[0]), int(self.shape[1])))
        object.__setattr__(self, "resolution", float(self.resolution))

    @classmethod
    def covering(cls, x0: float, y0: float, x1: float, y1: float, resolution: float) -> GridSpec:
        """The smallest grid with origin (x0, y0) whose cells cover [x0, x1] x [y0, y1]."""
        nx = max(1, int(math.ceil((x1 - x0) / resolution - 1e-9)))
        ny = max(1, int(math.ceil((y1 - y0) / resolution - 1e-9)))
        return cls((x0, y0), resolution, (ny, nx))

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) m of the grid's outer edges."""
        x0, y0 = self.origin
        ny, nx = self.shape
        return (x0, y0, x0 + nx * self.resolution, y0 + ny * self.resolution)

    def world_to_index(
        self, x: np.ndarray | float, y: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) int64 of the cells containing world points (may lie outside)."""
        ix = np.floor((np.asarray(x, dtype=np.float64) - self.origin[0]) / self.resolution)
        iy = np.floor((np.asarray(y, dtype=np.float64) - self.origin[1]) / self.resolution)
        return iy.astype(np.int64), ix.astype(np.int64)

    def index_to_world(
        self, row: np.ndarray | int, col: np.ndarray | int
    ) -> tuple[np.ndarray, np.ndarray]:
        """World (x, y) m of cell centres."""
        x = self.origin[0] + (np.asarray(col, dtype=np.float64) + 0.5) * self.resolution
        y = self.origin[1] + (np.asarray(row, dtype=np.float64) + 0.5) * self.resolution
        return x, y

    def contains(self, row: np.ndarray, col: np.ndarray) -> np.ndarray:
        """Boolean: index inside the grid."""
        ny, nx = self.shape
        r, c = np.asarray(row), np.asarray(col)
        return (r >= 0) & (r < ny) & (c >= 0) & (c < nx)

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) of every cell centre, each (ny, nx)."""
        ny, nx = self.shape
        return self.index_to_world(*np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij"))

    def zeros(self, fill: float = 0.0) -> np.ndarray:
        """A (ny, nx) float32 array filled with ``fill``."""
        return np.full(self.shape, fill, dtype=np.float32)


def cell_box(
    rows: NDArray[np.intp], cols: NDArray[np.intp], grow: int, shape: tuple[int, int]
) -> tuple[slice, slice]:
    """The box (row slice, column slice) of the cells ``(rows, cols)`` (not empty)
    grown by ``grow`` cells on every side, clipped to a grid of ``shape``: where a
    distance transform need be computed to be exact for every cell within ``grow``
    cells of them.

    >>> cell_box(np.array([3, 5]), np.array([0, 9]), 2, (10, 10))
    (slice(1, 8, None), slice(0, 10, None))
    """
    ny, nx = shape
    return (slice(max(0, int(rows.min()) - grow), min(ny, int(rows.max()) + grow + 1)),
            slice(max(0, int(cols.min()) - grow), min(nx, int(cols.max()) + grow + 1)))  # fmt: skip


def update_log_odds(
    log_odds: np.ndarray, inc: np.ndarray, l0: float, lo: float, hi: float
) -> np.ndarray:
    """Algorithm 1, line 3 with clamping: ``clip(l + inc - l0, lo, hi)`` computed in
    float64 and stored as float32 (the dtype of the map)."""
    out = np.asarray(log_odds, dtype=np.float64) + inc - l0
    return np.clip(out, lo, hi).astype(np.float32)


def probability(log_odds: np.ndarray) -> np.ndarray:
    """Algorithm 1, line 8: ``p = 1 - 1 / (1 + exp(l))`` (float64)."""
    return 1.0 / (1.0 + np.exp(-np.asarray(log_odds, dtype=np.float64)))


def log_odds_of(p: float) -> float:
    """``log(p / (1 - p))``."""
    return math.log(p / (1.0 - p))


def occupancy_masks(
    log_odds: ArrayLike, *, occupied: float = OCCUPIED_P, free: float = FREE_P
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Occupied (p >= ``occupied``) and free (p <= ``free``) masks of a log-odds grid.

    The comparison is made in log-odds, ``l >= log_odds_of(occupied) - 1e-7`` and
    ``l <= log_odds_of(free) + 1e-7``, so a cell exactly on a threshold counts.

    Parameters
    ----------
    log_odds : array, log-odds of occupancy (0 = the unknown prior)
    occupied, free : float
        Probability thresholds, ``0 < free < occupied < 1``.
    """
    if not 0.0 < free < occupied < 1.0:
        raise MappingInputError(
            f"thresholds must satisfy 0 < free < occupied < 1 (got free={free}, "
            f"occupied={occupied})"
        )
    lo = np.asarray(log_odds)
    occ = lo >= log_odds_of(occupied) - _LOG_ODDS_SLACK
    fre = lo <= log_odds_of(free) + _LOG_ODDS_SLACK
    return occ, fre


def classify(
    log_odds: ArrayLike, *, occupied: float = OCCUPIED_P, free: float = FREE_P
) -> NDArray[np.int8]:
    """int8 per cell: 1 occupied, 0 free, -1 unknown (the rule of :func:`occupancy_masks`).

    >>> classify([2.0, 0.0, -2.0]).tolist()
    [1, -1, 0]
    """
    occ, fre = occupancy_masks(log_odds, occupied=occupied, free=free)
    out = np.full(occ.shape, -1, dtype=np.int8)
    out[occ] = 1
    out[fre] = 0
    return out
