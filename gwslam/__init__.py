"""Guided-wave SLAM: correct odometry drift from the echoes (docs/slam.md).

Walls are the landmarks, each first-order echo a range to a wall, odometry the motion
model; a factor graph (gtsam, the ``[slam]`` extra) estimates poses and walls together,
and ogm builds the map from the corrected poses::

    ds = ogm.read_dataset("data.h5")
    m, result = gwslam.slam_map(ds)          # OccupancyMap with slam_pose, SlamResult
    ogm.write_map(m, "map.h5"); gwslam.write_tum(result.poses, "slam.tum")

``gwslam`` reads the dataset's A-scans and believed poses, never its ``truth``; gtsam is
imported only when a back end runs, so ``import gwslam`` works without it.
"""

from __future__ import annotations

from .errors import BackendUnavailableError, SlamInputError
from .params import BACKENDS, SlamParams
from .pipeline import SlamResult, reposition, slam, slam_map
from .tum import read_tum, write_tum

__all__ = [
    "BACKENDS",
    "BackendUnavailableError",
    "SlamInputError",
    "SlamParams",
    "SlamResult",
    "read_tum",
    "reposition",
    "slam",
    "slam_map",
    "write_tum",
]
