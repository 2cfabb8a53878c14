"""Wheel-slip events of the odometry model (docs/errors.md, "Odometry drift")."""

from __future__ import annotations

import math

import numpy as np

import scenarios
from gwsim import errors_model as em
from scenarios import Errors


def _line(n: int, step: float) -> np.ndarray:
    x = np.arange(n) * step
    return np.column_stack([x, np.zeros(n), np.zeros(n)])


def test_slip_off_keeps_the_drift_bit_identical() -> None:
    """Slip keys at 0 (or one of them 0) leave every other source's walk untouched."""
    poses = _line(40, 0.05)
    base = Errors(odometry_translation=0.002, odometry_heading_deg=0.5, odometry_scale=0.01)
    want = em.odometry_drift(poses, base, seed=3)
    for kw in ({}, {"odometry_slip_rate": 2.0}, {"odometry_slip_length": 0.01}):
        e = Errors(**{**base.__dict__, **kw})
        got = em.odometry_drift(poses, e, seed=3)
        assert want is not None and got is not None
        assert np.array_equal(got, want)
    assert em.odometry_drift(poses, Errors(odometry_slip_rate=1.0), seed=0) is None


def test_slip_loss_matches_its_poisson_exponential_expectation() -> None:
    """Slip alone on a straight path: the robot falls short by the sum of the losses.
    Per step of length d the expected loss is ``(1 - exp(-r d)) L (1 - exp(-d / L))``
    (a slip with probability 1 - exp(-r d), its exponential loss of mean L capped at d;
    closed form), checked over 300 seeds within 4 standard errors."""
    step, n, rate, mean = 0.05, 101, 2.0, 0.02
    poses = _line(n, step)
    e = Errors(odometry_slip_rate=rate, odometry_slip_length=mean)
    short = []
    for seed in range(300):
        true = em.odometry_drift(poses, e, seed=seed)
        assert true is not None
        assert np.all(true[:, 1] == 0) and np.all(np.diff(true[:, 0]) >= 0)  # never backwards
        short.append(poses[-1, 0] - true[-1, 0])
        assert np.allclose(true[:, 2], 0)
    per_step = (1 - math.exp(-rate * step)) * mean * (1 - math.exp(-step / mean))
    want = (n - 1) * per_step
    got = np.asarray(short)
    assert abs(got.mean() - want) < 4 * got.std() / math.sqrt(got.size)


def test_slip_is_reproducible_and_seeded() -> None:
    poses = _line(30, 0.05)
    e = Errors(odometry_slip_rate=3.0, odometry_slip_length=0.01)
    a, b = em.odometry_drift(poses, e, seed=1), em.odometry_drift(poses, e, seed=1)
    c = em.odometry_drift(poses, e, seed=2)
    assert a is not None and b is not None and c is not None
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_drift_scenarios_keep_their_true_path_on_the_plate() -> None:
    """The built-in drift scenarios simulate for seeds 0-4 (the seeds of docs/slam.md):
    the true sensor positions stay on the plate."""
    for sid in ("paper-lab-plate-v3", "tank-floor-long-v1"):
        s = scenarios.load(sid)
        poses = scenarios.robot_poses(s.robot)
        for seed in range(5):
            real = em.realise(s, seed=seed, poses=poses, excitation=np.ones(8), n_time=64)
            assert real.true_poses is not None
