"""Robot measurement poses from waypoints (pure geometry, no physics).

World frame: x right, y up, metres; headings counter-clockwise from +x, radians.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gwcore.frames import sensor_to_world as sensor_positions

from ._model import Robot

#: ``sensor_positions(poses, arrangements, offset)``: the floor's
#: :func:`gwcore.frames.sensor_to_world`, (n, a, 2) m.
__all__ = ["resample_path", "robot_poses", "sensor_positions"]


def resample_path(waypoints: NDArray[np.float64], step: float) -> NDArray[np.float64]:
    """Points every ``step`` metres of arc length along the polyline ``waypoints``.

    Parameters
    ----------
    waypoints : (n, 2) float, m
    step : float, m, > 0

    Returns
    -------
    (k, 2) float, m. The first waypoint is always the first point; the last waypoint is
    included when the length is not a multiple of ``step`` (within 1e-9 m).

    Examples
    --------
    >>> resample_path(np.array([[0.0, 0.0], [0.05, 0.0]]), 0.02)[:, 0].round(3).tolist()
    [0.0, 0.02, 0.04, 0.05]
    """
    wp = np.asarray(waypoints, dtype=float)
    if len(wp) == 1:
        return wp.copy()
    seg = np.diff(wp, axis=0)
    seglen = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(seglen)])
    total = cum[-1]
    n = int(np.floor(total / step + 1e-9))
    s = np.arange(n + 1) * step
    if total - s[-1] > 1e-9:
        s = np.append(s, total)
    x = np.interp(s, cum, wp[:, 0])
    y = np.interp(s, cum, wp[:, 1])
    return np.column_stack([x, y])


def robot_poses(robot: Robot) -> NDArray[np.float64]:
    """Poses ``(x m, y m, heading rad)`` of the robot along its path, shape (n, 3).

    With ``heading_deg = "along-path"`` the heading is the direction of the path segment
    the pose lies on (the last pose keeps the last segment's direction).
    """
    wp = np.asarray(robot.path, dtype=float)
    xy = resample_path(wp, robot.step)
    if isinstance(robot.heading_deg, str):  # "along-path"
        if len(xy) == 1:
            heading = np.zeros(1)
        else:
            d = np.diff(xy, axis=0)
            h = np.arctan2(d[:, 1], d[:, 0])
            heading = np.append(h, h[-1])
    else:
        heading = np.full(len(xy), np.deg2rad(robot.heading_deg))
    return np.column_stack([xy, heading])
