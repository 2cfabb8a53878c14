"""The particle-filter back end (gwslam.pf_backend, FastSLAM 2.0).

Truths: finite differences of the exact forward model for the vectorised Jacobians; the
constructed heading bias of the noise-free rectangle (tests/gwslam/conftest.py); the
odometry-only closed form for the position along a single wall (as
tests/gwslam/test_observability.py for the gtsam back end).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import gwslam
import ogm
from gwogm.cli import main
from gwslam import SlamParams
from gwslam.model import SensorGeometry, predict_range, range_jacobians, range_jacobians_many
from gwslam.pf_backend import solve
from tests.gwslam.conftest import HEADING_RATE_DEG, along_one_wall_inputs, odometry_only_sigma

GEO = SensorGeometry(
    arrangement=np.array([0.0, math.pi / 4, math.pi / 2]),
    generator=np.array([0.003, -0.002]),
    first=np.array([[0.025, 0.04], [-0.025, 0.04]]),
)
PF = SlamParams(noise="fixed")


@pytest.mark.parametrize(("arrangement", "direction"), [(0, 1), (1, -1), (2, 1), (2, -1)])
def test_the_vectorised_jacobians_are_the_forward_models_derivatives(
    arrangement: int, direction: int
) -> None:
    rng = np.random.default_rng(arrangement * 2 + (direction > 0))
    n = 40
    poses = np.column_stack([rng.uniform(0.2, 0.8, n), rng.uniform(0.2, 0.8, n),
                             rng.uniform(-0.3, 0.3, n)])  # fmt: skip
    lines = np.column_stack([rng.uniform(-0.4, 0.4, n) + [0.0, math.pi][direction < 0],
                             rng.uniform(1.2, 1.6, n)])  # fmt: skip
    lines[:, 1] *= np.where(direction < 0, -1.0, 1.0)
    z, hp, hl = range_jacobians_many(poses, lines, GEO, arrangement, direction)
    eps = 1e-7
    for k in range(n):
        zk = predict_range(poses[k], lines[k], GEO, arrangement, direction)
        assert z[k] == pytest.approx(zk, abs=1e-12)
        for c in range(3):  # world-frame x, y, heading
            dp = np.zeros(3)
            dp[c] = eps
            up = predict_range(poses[k] + dp, lines[k], GEO, arrangement, direction)
            down = predict_range(poses[k] - dp, lines[k], GEO, arrangement, direction)
            fd = (up - down) / (2 * eps)
            assert hp[k, c] == pytest.approx(fd, abs=1e-6)
        # and the scalar (body-frame) Jacobian turned into the world frame
        _, hb, hlb = range_jacobians(poses[k], lines[k], GEO, arrangement, direction)
        c, s = math.cos(poses[k, 2]), math.sin(poses[k, 2])
        assert hb[0, 0] == pytest.approx(hp[k, 0] * c + hp[k, 1] * s, abs=1e-12)
        assert hb[0, 2] == pytest.approx(hp[k, 2], abs=1e-12)
        assert np.allclose(hlb[0], hl[k], atol=1e-12)


def test_a_path_shorter_than_the_receiver_offset_predicts_nan() -> None:
    # a wall 2 cm to the side puts the generator's image 2 cm from the receiver:
    # L < |y_r| = 4.2 cm
    wall = np.array([[math.pi / 2, 0.019]])
    z, _, _ = range_jacobians_many(np.zeros((1, 3)), wall, GEO, 0, 1)
    assert math.isnan(predict_range(np.zeros(3), wall[0], GEO, 0, 1)) and math.isnan(z[0])


@pytest.fixture(scope="module")
def filtered(biased_loop: Path) -> tuple[gwslam.SlamResult, np.ndarray, np.ndarray]:
    ds = ogm.read_dataset(biased_loop)
    assert ds.truth is not None and ds.truth.pose is not None
    return gwslam.slam(ds, slam_params=PF, backend="pf"), ds.pose, ds.truth.pose


def test_the_filter_follows_the_biased_loop(
    filtered: tuple[gwslam.SlamResult, np.ndarray, np.ndarray],
) -> None:
    """The noise-free rectangle whose odometry heading lags 1 deg per metre: the
    believed loop ends 2.2 deg and centimetres off; the filter's path follows the true
    one to millimetres and its headings to a few tenths of a degree (a filter's
    estimate of an early heading uses the echoes up to that pose only: at most
    0.07-0.17 deg over pf seeds 0-3, where the gtsam smoother's is 0.07), and its bias
    estimate is the constructed rate (0.93-1.07 deg/m over those seeds)."""
    res, believed, true = filtered
    odo = np.hypot(*(believed[:, :2] - true[:, :2]).T)
    est = np.hypot(*(res.poses[:, :2] - true[:, :2]).T)
    assert odo.max() > 0.015
    assert est.max() < 0.003
    err = np.degrees(res.poses[:, 2] - true[:, 2])
    final = np.degrees(true[-1, 2] - believed[-1, 2])
    assert final == pytest.approx(2.2 * HEADING_RATE_DEG)
    assert np.max(np.abs(err)) < 0.25
    assert 0.8 * HEADING_RATE_DEG < np.degrees(res.heading_rate) < 1.2 * HEADING_RATE_DEG
    assert res.backend == "pf"


def test_same_seed_same_result_other_seed_other_draws(biased_loop: Path) -> None:
    ds = ogm.read_dataset(biased_loop)
    small = SlamParams(noise="fixed", pf_particles=200, tolerances=(0.008,))
    a = gwslam.slam(ds, slam_params=small, backend="pf")
    b = gwslam.slam(ds, slam_params=small, backend="pf")
    c = gwslam.slam(ds, slam_params=SlamParams(**{**small.__dict__, "pf_seed": 1}), backend="pf")
    assert np.array_equal(a.poses, b.poses) and np.array_equal(a.pose_sigma, b.pose_sigma)
    assert not np.array_equal(a.poses, c.poses)
    # ... and both draws describe the same loop
    assert np.max(np.hypot(*(a.poses[:, :2] - c.poses[:, :2]).T)) < 0.01


def test_along_one_wall_the_filter_keeps_the_odometrys_uncertainty() -> None:
    """A robot drives 1 m parallel to the wall y = 0 (exact ranges at the true poses,
    odometry 2 % long). The filter finds the distance to the wall, leaves the
    along-wall coordinate at the odometry's, and its particle spread along the wall is
    the odometry-only std (closed form of tests/gwslam/test_observability.py), not a
    position the wall cannot give; slips would widen it, so they are off here."""
    inputs, true = along_one_wall_inputs()
    believed = inputs[0]
    p = SlamParams(noise="fixed", pf_slip_rate=0.0, pf_particles=4000)
    sol = solve(*inputs, p)
    assert abs(sol.lines[0, 1]) < 1e-3  # the wall's distance, from 3 mm off
    assert np.max(np.abs(sol.poses[:, 1] - true[:, 1])) < 1e-3
    closed = odometry_only_sigma(p)
    sx, sy = sol.pose_sigma[-1, 0], sol.pose_sigma[-1, 1]
    assert sx == pytest.approx(closed, rel=0.1)
    assert sx > 0.015 and sy < 0.5 * sx
    assert abs(sol.poses[-1, 0] - believed[-1, 0]) < 0.5 * closed


def test_gwogm_slam_backend_pf(biased_loop: Path, tmp_path: Path) -> None:
    out = tmp_path / "pf.h5"
    assert main(["slam", str(biased_loop), "-o", str(out), "--backend", "pf",
                 "--particles", "300", "--seed", "3"]) == 0  # fmt: skip
    m = ogm.read_map(out)
    assert m.slam_backend == "pf" and m.slam_pose is not None
    ds = ogm.read_dataset(biased_loop)
    sp = SlamParams(noise="fixed", pf_particles=300, pf_seed=3)
    assert np.array_equal(m.slam_pose, gwslam.slam(ds, slam_params=sp, backend="pf").poses)


def test_the_pf_back_end_refuses_to_estimate_noise(biased_loop: Path) -> None:
    with pytest.raises(gwslam.SlamInputError, match="noise='fixed'"):
        gwslam.slam(ogm.read_dataset(biased_loop), backend="pf")


@pytest.mark.parametrize(
    ("name", "value"),
    [("pf_particles", 1), ("pf_seed", -1), ("pf_slip_rate", -0.1), ("pf_slip_sigma", math.nan)],
)
def test_bad_pf_parameters(name: str, value: float) -> None:
    with pytest.raises(gwslam.SlamInputError, match=name):
        SlamParams(**{name: value})
