"""Drift of the believed path against the true one: the ``pose`` section of the scores.

A dataset whose odometry drifted (scenario ``[errors]``, docs/errors.md) stores the pose
the robot believed as ``pose`` and the one the waves saw as ``truth/pose``. Mapping uses
the believed pose, so the drift moves the map; these numbers say by how much::

    {"final_drift_m", "rms_drift_m", "max_drift_m", "final_heading_drift_deg"}

Drift at pose i is ``|believed_xy_i - true_xy_i|`` (m); the heading drift is the
believed minus the true heading, wrapped to (-180, 180] degrees, its magnitude reported.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gwcore.frames import wrap_angle

from .errors import EvalInputError

__all__ = ["POSE_KEYS", "pose_drift"]

#: Keys of the ``pose`` section, in order.
POSE_KEYS = ("final_drift_m", "rms_drift_m", "max_drift_m", "final_heading_drift_deg")


def pose_drift(true_pose: Any, pose: Any) -> dict[str, float]:
    """Final, RMS and largest position drift and the final heading drift of a path.

    Parameters
    ----------
    true_pose : (P, 3) float, true x m, y m, heading rad (``truth/pose``)
    pose : (P, 3) float, believed pose (``pose``)

    Returns
    -------
    dict with the :data:`POSE_KEYS`: metres and degrees

    Examples
    --------
    >>> d = pose_drift([[0, 0, 0], [1, 0, 0]], [[0, 0, 0], [1.003, 0.004, 0.01]])
    >>> round(d["final_drift_m"], 6), round(d["final_heading_drift_deg"], 3)
    (0.005, 0.573)
    """
    t = np.asarray(true_pose, dtype=np.float64)
    b = np.asarray(pose, dtype=np.float64)
    if t.shape != b.shape or t.ndim != 2 or t.shape[1] != 3 or len(t) == 0:
        raise EvalInputError(
            f"truth/pose {t.shape} and pose {b.shape} must both be (n_poses, 3), n_poses >= 1"
        )
    d = np.hypot(b[:, 0] - t[:, 0], b[:, 1] - t[:, 1])
    dh = wrap_angle(b[-1, 2] - t[-1, 2])
    return {
        "final_drift_m": float(d[-1]),
        "rms_drift_m": float(np.sqrt(np.mean(d**2))),
        "max_drift_m": float(np.max(d)),
        "final_heading_drift_deg": float(abs(np.degrees(dh))),
    }
