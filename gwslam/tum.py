"""Trajectories as TUM text files (``timestamp tx ty tz qx qy qz qw`` per line), the
format ``evo`` and most SLAM tools read.

A planar pose ``(x, y, h)`` is written as ``(x, y, 0)`` with the quaternion of a turn
by ``h`` about z, ``(0, 0, sin(h/2), cos(h/2))``. The timestamp is the pose index (s):
the dataset records no times, and evo associates two files by equal timestamps.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gwcore.atomic import atomic_path

from .errors import SlamInputError

__all__ = ["write_tum", "read_tum", "tum_text"]


def tum_text(poses: NDArray[np.float64]) -> str:
    """The TUM lines of (P, 3) poses (x m, y m, heading rad), timestamp = pose index.

    Examples
    --------
    >>> print(tum_text(np.array([[1.0, 2.0, math.pi]])), end="")
    0 1.000000000 2.000000000 0 0 0 1.000000000000 0.000000000000
    """
    q = np.asarray(poses, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != 3:
        raise SlamInputError(f"poses must be (n_poses, 3), got {q.shape}")
    lines = []
    for i, (x, y, h) in enumerate(q):
        qz, qw = math.sin(0.5 * h), math.cos(0.5 * h)
        lines.append(f"{i} {x:.9f} {y:.9f} 0 0 0 {qz:.12f} {qw:.12f}\n")
    return "".join(lines)


def write_tum(poses: NDArray[np.float64], path: str | os.PathLike[str]) -> Path:
    """Write the TUM file of (P, 3) poses atomically; returns its path."""
    with atomic_path(path, suffix=".tum") as tmp:
        Path(tmp).write_text(tum_text(poses), encoding="utf-8")
    return Path(path)


def read_tum(path: str | os.PathLike[str]) -> NDArray[np.float64]:
    """(P, 3) planar poses of a TUM file (its z, roll and pitch are ignored)."""
    try:
        rows = np.loadtxt(path, comments="#", ndmin=2)
    except (OSError, ValueError) as e:
        raise SlamInputError(f"{path}: not a TUM trajectory ({e})") from None
    if rows.shape[1] != 8:
        raise SlamInputError(f"{path}: a TUM line has 8 numbers, found {rows.shape[1]}")
    qx, qy, qz, qw = rows[:, 4], rows[:, 5], rows[:, 6], rows[:, 7]
    h = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy**2 + qz**2))
    return np.column_stack([rows[:, 1], rows[:, 2], h])
