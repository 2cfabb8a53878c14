"""Coordinate frames shared by every stage.

World frame: x right, y up, metres; headings and angles counter-clockwise from +x,
radians. A robot pose is ``(x, y, heading)``. Each EMAT set (an *arrangement*) is turned
by its arrangement angle from the heading; its *sensor frame* has x along the generator's
wave axis and y to its left, so a sensor-frame point ``(ox, oy)`` sits at

    world = (x, y) + R(heading + arrangement) @ (ox, oy).

Examples
--------
>>> import numpy as np
>>> poses = np.array([[1.0, 2.0, np.pi / 2]])
>>> sensor_to_world(poses, np.array([0.0]), (0.1, 0.0)).round(12).tolist()
[[[1.0, 2.1]]]
>>> float(wrap_angle(3 * np.pi / 2)) == -np.pi / 2
True
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["TWO_PI", "beam_angles", "sensor_to_world", "wrap_angle"]

TWO_PI = 2.0 * np.pi


def wrap_angle(angle: ArrayLike) -> Any:
    """Angle(s) wrapped to (-pi, pi], rad.

    Exact: the result equals ``angle - 2 pi n`` for an integer n with no rounding (the
    IEEE remainder, as :func:`math.remainder`, with -pi mapped to pi), because
    :func:`numpy.fmod` is exact and the one correction that follows subtracts numbers
    within a factor of two of each other.

    Parameters
    ----------
    angle : float or array, rad

    Returns
    -------
    float or ndarray of float64, rad, in (-pi, pi]
    """
    a = np.asarray(angle, dtype=np.float64)
    r = np.fmod(a, TWO_PI)
    r = np.where(r > np.pi, r - TWO_PI, r)
    r = np.where(r <= -np.pi, r + TWO_PI, r)
    return r if r.ndim else float(r)


def beam_angles(poses: NDArray[np.float64], arrangements: NDArray[np.float64]) -> Any:
    """World direction of every arrangement's wave axis at every pose, (P, A) rad.

    Not wrapped: ``heading + arrangement`` as the simulator and the mapper use it.
    """
    return np.asarray(poses)[:, 2][:, None] + np.asarray(arrangements)[None, :]


def sensor_to_world(
    poses: NDArray[np.float64],
    arrangements: NDArray[np.float64],
    offset: ArrayLike,
) -> NDArray[np.float64]:
    """World positions of one sensor-frame point for every pose and arrangement.

    Parameters
    ----------
    poses : (P, 3) float, (m, m, rad)
    arrangements : (A,) float, rad, relative to the heading
    offset : (2,) float, m, in the sensor frame (x along the generator's wave axis)

    Returns
    -------
    (P, A, 2) float64, m
    """
    p = np.asarray(poses, dtype=np.float64)
    ang = beam_angles(p, np.asarray(arrangements, dtype=np.float64))
    c, s = np.cos(ang), np.sin(ang)
    ox, oy = (float(v) for v in np.asarray(offset, dtype=np.float64).reshape(2))
    x = p[:, 0][:, None] + c * ox - s * oy
    y = p[:, 1][:, None] + s * ox + c * oy
    return np.stack([x, y], axis=-1)
