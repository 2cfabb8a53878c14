"""gwsim.Sensor: sensing one pose at a time.

Outside truth: the batch simulator (``gwsim.simulate_dataset``) on the same scenario,
seed and poses, with every ``[errors]`` source on, must give the same file content bit
for bit (A-scans, believed and true poses, arrival truth)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import gwsim
import scenarios
from gwcore.measurement import write_measurements
from gwsim.sensor import Sensor
from ogm import read_dataset

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "explore"))
from explore_cases import small  # noqa: E402

ERRORS = {
    "errors.odometry_translation": 0.002,
    "errors.odometry_heading_deg": 0.5,
    "errors.odometry_scale": 0.01,
    "errors.placement_tolerance": 0.0005,
    "errors.coupling_db": 0.5,
    "errors.coherent_noise_db": -40.0,
}


def test_measuring_the_path_reproduces_the_batch_dataset(tmp_path: Path) -> None:
    s = small(ERRORS)
    gwsim.simulate_dataset(s, tmp_path / "batch.h5", seed=5, workers=1, progress=False)
    sensor = Sensor(s, seed=5)
    ms = [sensor.measure(p) for p in scenarios.robot_poses(s.robot)]
    write_measurements(tmp_path / "online.h5", sensor.header, ms)
    a, b = read_dataset(tmp_path / "batch.h5"), read_dataset(tmp_path / "online.h5")
    assert np.array_equal(a.ascan.load(), b.ascan.load())
    assert np.array_equal(a.pose, b.pose)
    assert a.truth is not None and b.truth is not None
    assert a.truth.pose is not None and np.array_equal(a.truth.pose, b.truth.pose)
    assert not np.array_equal(a.truth.pose, a.pose)  # the drift is on
    for k, v in a.truth.arrivals.items():
        assert np.array_equal(v, b.truth.arrivals[k]), k


def test_same_seed_and_poses_give_the_same_measurements_any_path() -> None:
    s = small(ERRORS)
    poses = [(0.2, 0.2, 0.0), (0.25, 0.18, 0.3), (0.3, 0.22, -0.2)]
    one, two = Sensor(s, seed=9), Sensor(s, seed=9)
    for p in poses:
        m1, m2 = one.measure(p), two.measure(p)
        assert np.array_equal(m1.ascan, m2.ascan)
        assert m1.true_pose is not None and np.array_equal(m1.true_pose, m2.true_pose)
    other = Sensor(s, seed=10).measure(poses[0])
    assert not np.array_equal(other.ascan, Sensor(s, seed=9).measure(poses[0]).ascan)


def test_a_refused_move_leaves_the_sensor_as_it_was() -> None:
    import pytest

    from gwsim.errors import SimulationInputError

    s = small(ERRORS)
    a, b = Sensor(s, seed=4), Sensor(s, seed=4)
    a.measure((0.2, 0.2, 0.0))
    with pytest.raises(SimulationInputError, match="off the plate"):
        a.measure((0.9, 0.2, 0.0))  # the plate ends at x = 0.6 m
    got = a.measure((0.25, 0.2, 0.0))
    b.measure((0.2, 0.2, 0.0))
    want = b.measure((0.25, 0.2, 0.0))
    assert got.index == want.index == 1
    assert np.array_equal(got.ascan, want.ascan)
    assert got.true_pose is not None and np.array_equal(got.true_pose, want.true_pose)
