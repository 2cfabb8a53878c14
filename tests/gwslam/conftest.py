"""Shared data of the gwslam tests: a rectangle plate (tests/ogm/synth.py, closed-form
A-scans, no gwsim) driven round a loop by a robot whose heading drifts at a known
constant rate; a robot driving along one straight wall."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gwslam import SlamParams
from gwslam.model import SensorGeometry, predict_range
from gwslam.problem import Observations
from tests.ogm import synth

#: deg per m: the odometry heading's constant bias of the rectangle test.
HEADING_RATE_DEG = 1.0
#: The believed loop: a 0.7 x 0.4 m rectangle in the 1.2 x 1.0 m plate, 5 cm steps.
LOOP = ((0.25, 0.3), (0.95, 0.3), (0.95, 0.7), (0.25, 0.7), (0.25, 0.3))
STEP = 0.05


def believed_loop() -> np.ndarray:
    """(P, 3) poses every STEP along LOOP, heading 0 (the robot crabs round it)."""
    pts = [LOOP[0]]
    for (x0, y0), (x1, y1) in zip(LOOP[:-1], LOOP[1:], strict=True):
        n = int(round(math.hypot(x1 - x0, y1 - y0) / STEP))
        pts += [(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n) for k in range(1, n + 1)]
    xy = np.asarray(pts, dtype=np.float64)
    return np.column_stack([xy, np.zeros(len(xy))])


def biased_truth(believed: np.ndarray, rate_deg_per_m: float) -> np.ndarray:
    """True poses of a robot whose odometry heading lags the truth by ``rate`` per metre
    travelled (zero at pose 0): each reported step ``db`` was truly ``R(e_{i-1}) db``
    with ``e = rate s``, and the true heading is the believed plus ``e`` (the model of
    gwsim.errors_model.odometry_drift with a constant heading rate)."""
    db = np.diff(believed[:, :2], axis=0)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(db[:, 0], db[:, 1]))])
    e = np.radians(rate_deg_per_m) * s
    c, sn = np.cos(e[:-1]), np.sin(e[:-1])
    step = np.column_stack([c * db[:, 0] - sn * db[:, 1], sn * db[:, 0] + c * db[:, 1]])
    true = believed.copy()
    true[1:, :2] = believed[0, :2] + np.cumsum(step, axis=0)
    true[:, 2] = believed[:, 2] + e
    return true


@pytest.fixture(scope="session")
def biased_loop(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A noise-free dataset of the loop with the constant heading bias, truth included."""
    believed = believed_loop()
    true = biased_truth(believed, HEADING_RATE_DEG)
    path = tmp_path_factory.mktemp("slam") / "biased-loop.h5"
    return synth.write_dataset(path, believed, true_poses=true, with_truth=True)


#: The single-wall drive: the 90 deg arrangement's backward beam hears the line y = 0
#: (n = (0, -1), seen from y > 0) from N poses STEP apart at y = 0.4 m.
WALL_GEO = SensorGeometry(
    arrangement=np.array([math.pi / 2]),
    generator=np.zeros(2),
    first=np.array([[0.025, 0.04], [-0.025, 0.04]]),
)
WALL = np.array([-math.pi / 2, 0.0])
WALL_STEP, WALL_POSES = 0.05, 21


def along_one_wall_inputs() -> tuple:
    """``(believed, initial, lines, obs, geo)`` for a back end's ``solve`` and the true
    poses: the odometry over-reports the distance by 2 %, the ranges are the exact
    forward model at the true poses (noise-free), the fitted line starts 3 mm off."""
    n = WALL_POSES
    x = np.arange(n) * WALL_STEP
    believed = np.column_stack([x, np.full(n, 0.40), np.zeros(n)])
    true = np.column_stack([x / 1.02, np.full(n, 0.40), np.zeros(n)])
    z = np.array([predict_range(q, WALL, WALL_GEO, 0, -1) for q in true])
    obs = Observations(
        pose=np.arange(n), arrangement=np.zeros(n, dtype=np.intp),
        direction=np.full(n, -1), range=z, wall=np.zeros(n, dtype=np.intp),
    )  # fmt: skip
    return (believed, believed, WALL[None, :] + [0.0, 0.003], obs, WALL_GEO), true


def odometry_only_sigma(p: SlamParams) -> float:
    """m, first-order odometry-only std of x at the last pose of the single-wall drive:
    the start prior, N-1 steps of the translation random walk (``t^2 d + f^2`` each)
    and the run's scale (prior std ``s``, times the distance ``D``):
    ``sqrt(s0^2 + (N - 1)(t^2 d + f^2) + (s D)^2)``."""
    n, d = WALL_POSES, WALL_STEP
    return math.sqrt(
        p.start_sigma**2
        + (n - 1) * (p.odometry_translation**2 * d + p.odometry_floor**2)
        + (p.odometry_scale * (n - 1) * d) ** 2
    )
