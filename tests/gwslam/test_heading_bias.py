"""A noise-free rectangle with a known constant heading bias: SLAM recovers it.

The truth is constructed (tests/gwslam/conftest.py): the odometry's heading lags the
true one by 1 deg per metre, so after the 2.2 m loop it is 2.2 deg off and the believed
path misses the true one by centimetres; the A-scans are closed-form image-source
echoes at the true poses (tests/ogm/synth.py). The SLAM step sees only the A-scans and
the believed poses.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ogm
from tests.gwslam.conftest import HEADING_RATE_DEG

pytest.importorskip("gtsam")

import gwslam  # noqa: E402


@pytest.fixture(scope="module")
def result(biased_loop: Path) -> gwslam.SlamResult:
    return gwslam.slam(ogm.read_dataset(biased_loop))


@pytest.fixture(scope="module")
def corrected(
    biased_loop: Path, result: gwslam.SlamResult
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ds = ogm.read_dataset(biased_loop)
    assert ds.truth is not None and ds.truth.pose is not None
    return result.poses, ds.pose, ds.truth.pose


def test_most_of_the_bias_is_taken_as_a_constant_and_no_scale_is_invented(
    result: gwslam.SlamResult,
) -> None:
    """The run's heading-rate unknown takes most of the constructed 1 deg/m (the
    heading random walk, which can explain the same curve over 2.2 m, takes the rest:
    the split follows the two priors); the path's length was reported exactly, and the
    estimated scale error says so."""
    assert 0.7 * HEADING_RATE_DEG < np.degrees(result.heading_rate) < 1.05 * HEADING_RATE_DEG
    assert abs(result.scale) < 1e-3


def test_the_heading_bias_is_recovered_within_a_tenth_of_a_degree(
    corrected: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> None:
    est, believed, true = corrected
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(believed[:, :2], axis=0).T))])
    # the odometry is 2.2 deg off at the end: the test is not passed by doing nothing
    assert np.degrees(true[-1, 2] - believed[-1, 2]) == pytest.approx(2.2 * HEADING_RATE_DEG)
    err = np.degrees(est[:, 2] - true[:, 2])
    assert np.max(np.abs(err)) < 0.1, err
    # the bias as a rate: the slope of the correction against the distance travelled
    rate = np.polyfit(travelled, np.degrees(est[:, 2] - believed[:, 2]), 1)[0]
    assert rate == pytest.approx(HEADING_RATE_DEG, abs=0.1)


def test_the_positions_follow_the_true_path(
    corrected: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> None:
    est, believed, true = corrected
    odo = np.hypot(*(believed[:, :2] - true[:, :2]).T)
    slam = np.hypot(*(est[:, :2] - true[:, :2]).T)
    assert odo.max() > 0.01  # the believed loop is centimetres off
    assert slam.max() < 0.1 * odo.max()
