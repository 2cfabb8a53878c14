"""Trajectory errors by evo: the ``trajectory`` section of the scores (docs/slam.md).

A map made by ``gwogm slam`` carries the corrected poses (``slam/pose``); when its
dataset has the true ones (``truth/pose``), the scores gain::

    {"trajectory": {"estimate": "slam", "backend", "n_poses",
                    "ape": {"translation": {"rmse_mm", "median_mm", "max_mm"},
                            "heading": {"rmse_deg", "median_deg", "max_deg"}},
                    "ape_aligned": {...as ape...},
                    "rpe": {"delta_m", "translation": {...}, "heading": {...}},
                    "odometry": {"ape", "ape_aligned", "rpe"},
                    "map_aligned": {...as map...}}}

Every number is evo's own (``evo.core.metrics``): ``APE`` of the translation part and of
the rotation angle (deg), unaligned (the map frame is the start pose's) and after evo's
Umeyama alignment (``evo_ape --align``: the best rotation and translation, no scale),
and ``RPE`` over pose pairs 1 m of path apart (``evo_rpe --delta 1 --delta_unit m``).
The poses go to evo as :mod:`gwslam.tum` writes them (z = 0, a turn about z,
timestamp = pose index), so ``evo_ape tum truth.tum slam.tum`` on the files of
``gwogm slam`` gives the same figures (tested). ``odometry`` is the same for the
dataset's believed poses, for comparison.

``map_aligned`` (added by :func:`eval.scores.score_objects`) scores the map against the
true geometry moved into the estimate's frame by the inverse of that alignment
(:func:`rigid_alignment`): the map's error once the one rotation and translation the
echoes cannot fix (docs/slam.md, "What is observable") is taken out, as evo does for the
trajectory.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import EvalInputError

__all__ = [
    "RPE_DELTA_M",
    "STAT_KEYS",
    "rigid_alignment",
    "to_evo",
    "trajectory_errors",
    "trajectory_scores",
]

#: m of path between the two poses of a relative-error pair.
RPE_DELTA_M = 1.0
#: evo statistics reported, with the suffix of their keys.
STAT_KEYS = ("rmse", "median", "max")


def _evo() -> Any:
    try:
        from evo.core import metrics, sync, trajectory
    except ImportError:
        raise EvalInputError(
            "scoring a SLAM trajectory needs the 'evo' package (pip install 'gwogm[slam]')"
        ) from None
    return metrics, sync, trajectory


def to_evo(poses: NDArray[np.float64]) -> Any:
    """A ``PoseTrajectory3D`` of (P, 3) planar poses: z = 0, a turn by the heading
    about z, timestamps = pose index (s), as :func:`gwslam.tum.tum_text` writes them
    (rounded to its digits, so the file and this give the same numbers)."""
    _, _, trajectory = _evo()
    q = np.asarray(poses, dtype=np.float64)
    half = 0.5 * q[:, 2]
    xyz = np.column_stack([np.round(q[:, 0], 9), np.round(q[:, 1], 9), np.zeros(len(q))])
    wxyz = np.column_stack(
        [np.round(np.cos(half), 12), np.zeros(len(q)), np.zeros(len(q)), np.round(np.sin(half), 12)]
    )
    return trajectory.PoseTrajectory3D(
        positions_xyz=xyz, orientations_quat_wxyz=wxyz, timestamps=np.arange(len(q), dtype=float)
    )


def rigid_alignment(
    true_pose: Any, estimate: Any
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The rigid motion ``x -> R x + t`` that best lays the estimate's positions on the
    true ones: evo's Umeyama alignment (rotation and translation, no scale), the one
    ``ape_aligned`` applies. Returns ``R`` (2, 2) and ``t`` (2,) m; both trajectories
    (P, 3) x m, y m, heading rad."""
    from evo.core import geometry

    _evo()
    ref, est = to_evo(np.asarray(true_pose)), to_evo(np.asarray(estimate))
    r, t, _ = geometry.umeyama_alignment(est.positions_xyz.T, ref.positions_xyz.T, False)
    return np.asarray(r, dtype=np.float64)[:2, :2], np.asarray(t, dtype=np.float64)[:2]


def _stats(metric: Any, scale: float, unit: str) -> dict[str, float]:
    s = metric.get_all_statistics()
    return {f"{k}_{unit}": float(s[k]) * scale for k in STAT_KEYS}


def trajectory_errors(true_pose: Any, estimate: Any) -> dict[str, Any]:
    """APE (unaligned and aligned) and RPE of ``estimate`` against ``true_pose``,
    both (P, 3) x m, y m, heading rad, by evo's metrics (module docstring)."""
    metrics, sync, _ = _evo()
    t = np.asarray(true_pose, dtype=np.float64)
    e = np.asarray(estimate, dtype=np.float64)
    if t.shape != e.shape or t.ndim != 2 or t.shape[1] != 3 or len(t) < 2:
        raise EvalInputError(
            f"truth/pose {t.shape} and the estimate {e.shape} must both be (n_poses, 3), "
            "n_poses >= 2"
        )
    trans = metrics.PoseRelation.translation_part
    angle = metrics.PoseRelation.rotation_angle_deg

    def ape(aligned: bool) -> dict[str, Any]:
        ref, est = sync.associate_trajectories(to_evo(t), to_evo(e))
        if aligned:
            est.align(ref)
        out = {}
        for name, rel, scale, unit in (("translation", trans, 1e3, "mm"),
                                       ("heading", angle, 1.0, "deg")):  # fmt: skip
            m = metrics.APE(rel)
            m.process_data((ref, est))
            out[name] = _stats(m, scale, unit)
        return out

    def rpe() -> dict[str, Any]:
        ref, est = sync.associate_trajectories(to_evo(t), to_evo(e))
        out: dict[str, Any] = {"delta_m": RPE_DELTA_M}
        for name, rel, scale, unit in (("translation", trans, 1e3, "mm"),
                                       ("heading", angle, 1.0, "deg")):  # fmt: skip
            m = metrics.RPE(rel, delta=RPE_DELTA_M, delta_unit=metrics.Unit.meters)
            try:
                m.process_data((ref, est))
            except metrics.MetricsException:  # a path shorter than the delta
                out[name] = {f"{k}_{unit}": math.nan for k in STAT_KEYS}
                continue
            out[name] = _stats(m, scale, unit)
        return out

    return {"ape": ape(False), "ape_aligned": ape(True), "rpe": rpe()}


def trajectory_scores(
    true_pose: Any, estimate: Any, believed: Any, *, backend: str = ""
) -> dict[str, Any]:
    """The ``trajectory`` section: :func:`trajectory_errors` of the SLAM estimate, and
    the same of the believed (odometry) poses under ``odometry``."""
    out: dict[str, Any] = {
        "estimate": "slam",
        "backend": backend,
        "n_poses": int(np.asarray(estimate).shape[0]),
    }
    out.update(trajectory_errors(true_pose, estimate))
    out["odometry"] = trajectory_errors(true_pose, believed)
    return out
