"""What one straight wall tells: the distance to it, not the position along it.

A robot drives 1 m parallel to a single wall (y = 0) whose echoes it hears (the 90 deg
arrangement's backward beam, ranges from the exact forward model at the true poses,
noise-free). Its odometry over-reports the distance by 2 %, and the wall mapper's line
starts 3 mm off. The estimator must find the wall's distance and leave
the along-wall coordinate where the odometry put it, with the odometry's uncertainty:
its gtsam marginal std must be the odometry-only value (closed form in conftest.py), not a
number the wall pretends to know.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("gtsam")

from gwslam import SlamParams  # noqa: E402
from gwslam.gtsam_backend import solve  # noqa: E402
from tests.gwslam import conftest  # noqa: E402

WALL = conftest.WALL


@pytest.fixture(scope="module")
def along_one_wall() -> tuple:
    inputs, true = conftest.along_one_wall_inputs()
    sol = solve(*inputs, SlamParams(), marginals=True)
    return sol, true, inputs[0]


def test_the_distance_to_the_wall_is_found(along_one_wall: tuple) -> None:
    sol, true, _ = along_one_wall
    assert abs(sol.lines[0, 1] - WALL[1]) < 1e-4  # from 3 mm off
    assert abs(sol.lines[0, 0] - WALL[0]) < math.radians(0.01)
    assert np.max(np.abs(sol.poses[:, 1] - true[:, 1])) < 1e-4


def test_the_along_wall_coordinate_is_not_invented(along_one_wall: tuple) -> None:
    sol, true, believed = along_one_wall
    # the odometry is 19.6 mm long over the metre; the estimate stays with it
    assert believed[-1, 0] - true[-1, 0] == pytest.approx(1.0 - 1.0 / 1.02)
    assert abs(sol.poses[-1, 0] - believed[-1, 0]) < 1e-3
    assert abs(sol.bias[1]) < 1e-3  # no scale error made up to explain nothing


def test_the_marginal_covariance_says_the_along_wall_coordinate_is_unknown(
    along_one_wall: tuple,
) -> None:
    """Odometry-only std of x at the last pose, first order
    (:func:`tests.gwslam.conftest.odometry_only_sigma`)."""
    sol, _, _ = along_one_wall
    closed = conftest.odometry_only_sigma(SlamParams())
    sx, sy = sol.pose_sigma[-1, 0], sol.pose_sigma[-1, 1]
    assert sx == pytest.approx(closed, rel=0.05)
    assert sx > 0.015  # centimetres: unobservable from the wall
    # across the wall the ranges pin the distance; what is left of y's std is the
    # wall's direction relative to the start heading, known only through the odometry's
    # heading walk (1 deg/sqrt(m): ~0.5 deg, 8 mm at 1 m); with a tight heading it goes, and
    # x stays unknown
    assert sy < 0.5 * sx
    tight = SlamParams(odometry_heading_deg=0.01, heading_rate_deg=0.01)
    sol2 = solve(*conftest.along_one_wall_inputs()[0], tight, marginals=True)
    # (one range per pose: about one range's std, 2 mm)
    assert sol2.pose_sigma[-1, 1] < 1.25 * tight.range_sigma < 0.015 < sol2.pose_sigma[-1, 0]
    # the covariance's long axis is the wall's direction
    w, v = np.linalg.eigh(sol.position_cov[-1])
    assert abs(v[0, np.argmax(w)]) > 0.99
