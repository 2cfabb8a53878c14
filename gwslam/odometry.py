"""The motion model: relative motions of the believed poses and their stds per step."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .params import SlamParams

__all__ = ["relative_motions", "step_covariances", "corrected_motion"]


def relative_motions(poses: NDArray[np.float64]) -> NDArray[np.float64]:
    """The odometry between consecutive poses in the frame of the first, (P-1, 3):
    ``(dx m, dy m, dh rad)``, ``R(h_{i-1})^T (t_i - t_{i-1})`` and the heading change
    wrapped to (-pi, pi] (gtsam's ``Pose2.between``).

    Examples
    --------
    >>> relative_motions(np.array([[0, 0, np.pi / 2], [0, 1, np.pi / 2]])).round(12).tolist()
    [[1.0, 0.0, 0.0]]
    """
    p = np.asarray(poses, dtype=np.float64)
    d = np.diff(p[:, :2], axis=0)
    c, s = np.cos(p[:-1, 2]), np.sin(p[:-1, 2])
    dh = np.remainder(np.diff(p[:, 2]) + math.pi, 2 * math.pi) - math.pi
    return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], dh])


def step_covariances(poses: NDArray[np.float64], p: SlamParams) -> NDArray[np.float64]:
    """Covariance of each step's relative motion, (P-1, 3, 3) in the body frame of its
    first pose (dx, dy, dh), about the motion corrected for the run's scale and
    heading-rate bias (estimated apart): translation ``t^2 d + f^2`` per coordinate,
    heading ``h^2 d + f^2``; ``d`` the step's length (m), ``t``, ``h`` the
    :class:`SlamParams` random walks (h in rad), ``f`` the floor."""
    q = np.asarray(poses, dtype=np.float64)
    rel = relative_motions(q)
    d = np.hypot(rel[:, 0], rel[:, 1])
    f = p.odometry_floor
    cov = np.zeros((d.size, 3, 3))
    cov[:, 0, 0] = cov[:, 1, 1] = p.odometry_translation**2 * d + f**2
    cov[:, 2, 2] = math.radians(p.odometry_heading_deg) ** 2 * d + f**2
    return cov


def corrected_motion(rel: NDArray[np.float64], bias: NDArray[np.float64]) -> NDArray[np.float64]:
    """A step's motion (3,) ``(dx, dy, dh)`` as reported, corrected for the run's
    ``bias = (heading rate rad/m, scale)``: ``(dx, dy) / (1 + s)``, ``dh + rate d``
    (``d`` the reported length; the odometry reports ``1 + s`` times the distance and
    turns ``rate`` per metre less than the robot).

    Examples
    --------
    >>> corrected_motion(np.array([1.02, 0.0, 0.0]), np.array([0.01, 0.02])).round(6).tolist()
    [1.0, 0.0, 0.0102]
    """
    d = math.hypot(float(rel[0]), float(rel[1]))
    k = 1.0 / (1.0 + float(bias[1]))
    return np.array([rel[0] * k, rel[1] * k, rel[2] + float(bias[0]) * d])
