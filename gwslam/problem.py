"""What a back end is given and what it returns: the range observations of the walls
and the solution (poses, walls, bias, marginals), shared by :mod:`gwslam.gtsam_backend`
and :mod:`gwslam.pf_backend`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .variance import VarianceComponents

__all__ = ["Observations", "Solution"]


@dataclass(frozen=True)
class Observations:
    """Range observations of walls, one row per echo.

    Attributes
    ----------
    pose, arrangement, wall : (n,) int, indices
    direction : (n,) int, +1 forward, -1 backward
    range : (n,) float, m
    """

    pose: NDArray[np.intp]
    arrangement: NDArray[np.intp]
    direction: NDArray[np.int64]
    range: NDArray[np.float64]
    wall: NDArray[np.intp]

    def __len__(self) -> int:
        return int(self.range.size)


@dataclass(frozen=True)
class Solution:
    """Estimated poses ((P, 3) m, m, rad), walls ((W, 2) rad, m), the odometry's bias
    ((2,): heading rate rad/m, scale; :func:`gwslam.odometry.corrected_motion`), and,
    when asked for, each pose's marginal std in the world frame ((P, 3): x m, y m,
    heading rad) and the 2 x 2 world-frame position covariance ((P, 2, 2) m^2)."""

    poses: NDArray[np.float64]
    lines: NDArray[np.float64]
    bias: NDArray[np.float64]
    pose_sigma: NDArray[np.float64] | None
    position_cov: NDArray[np.float64] | None
    iterations: int
    error: float
    components: VarianceComponents | None = None
    #: the factor graph, its solution and each key's tangent dimension (for
    #: :func:`gwslam.variance.information` and studies of the solution)
    graph: Any = None
    values: Any = None
    dims: dict[int, int] | None = None
