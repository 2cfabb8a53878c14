"""The [errors] table (gwsim.errors_model): each error source changes what it should and
nothing else, and with every source off the A-scans are those without the table.

Outside truths: the white-noise stream of pose i is ``SeedSequence(seed, spawn_key=(i,))``
(gwsim.simulate, unchanged since before the table existed); arrival times are path length
over velocity (docs/physics.md, section 8); a random walk with step variance s^2 d has a spread of
s sqrt(distance).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
from simcases import rectangle

import scenarios
from gwsim import errors_model as em
from gwsim.errors import SimulationInputError
from gwsim.simulate import PoseSimulator, simulate_dataset

#: Seeds of the random-walk spread check; the std of a std estimate from 2 x 200 normals
#: is ~3.5 %, so 12 % is more than 3 sigma.
N_SEEDS = 200
SPREAD_RTOL = 0.12
C_T = 3200.0


def _with(s: scenarios.Scenario, **errors: float) -> scenarios.Scenario:
    return replace(s, errors=scenarios.Errors(**errors))


def _line(**errors: float) -> scenarios.Scenario:
    """Three poses 0.2 m apart along y = 0.5 m, one arrangement, SNR 200 dB, 0.8 ms."""
    s = rectangle(duration=0.8e-3, order=1, step=0.2, path="[[0.5, 0.5], [0.9, 0.5]]")
    return _with(s, **errors)


def _rows(sim: PoseSimulator, pose: int, seed: int = 3) -> dict[str, np.ndarray]:
    return sim.run_pose(pose, seed).arrivals


def test_all_off_is_the_plain_noise_stream() -> None:
    """With the table present and all zero, pose i is the noise-free synthesis plus the
    noise of SeedSequence(seed, (i,)), exactly as without the table."""
    s = rectangle(duration=0.8e-3, snr=30.0)
    text = scenarios.to_toml(s)
    assert "[errors]" in text and scenarios.loads(text) == s
    sim = PoseSimulator(s)
    got = sim.run_pose(0, 11).ascan
    rng = np.random.default_rng(np.random.SeedSequence(11, spawn_key=(0,)))
    angle, paths = sim.trace(0, 0)
    for r in range(len(sim.receivers)):
        clean, _ = sim.synth.ascan(paths[r], angle)
        want = sim.electronics.apply(clean, sim.time, rng).astype(np.float32)
        assert got[0, r].tobytes() == want.tobytes()
    assert sim.true_poses is None and sim.coherent is None


def test_all_off_dataset_is_bit_identical(tmp_path: Path) -> None:
    """A file with the [errors] table at 0 equals the one without: every dataset and
    attribute, and no truth/pose."""
    plain = rectangle(duration=0.6e-3, snr=30.0, step=0.3, path="[[0.5, 0.5], [1.1, 0.5]]")
    text = scenarios.to_toml(plain).replace("[errors]\n", "[errors]\n# all zero, explicitly\n")
    zero = scenarios.loads(text.replace("coupling_db = 0.0", "coupling_db = 0"))
    a = simulate_dataset(plain, tmp_path / "a.h5", seed=5, workers=1, progress=False)
    b = simulate_dataset(zero, tmp_path / "b.h5", seed=5, workers=1, progress=False)
    with h5py.File(a) as fa, h5py.File(b) as fb:
        assert fa["ascan"][()].tobytes() == fb["ascan"][()].tobytes()
        assert "pose" not in fa["truth"] and "pose" not in fb["truth"]
        for k in ("time", "amplitude", "path_length"):
            assert np.array_equal(fa["truth/arrivals"][k][()], fb["truth/arrivals"][k][()])
        assert dict(fa.attrs) == dict(fb.attrs)


@pytest.mark.parametrize("e", [0.01, -0.004])
def test_velocity_error_scales_every_arrival_time(e: float) -> None:
    """Same paths, every truth time times 1/(1+e); the file reports the nominal velocity."""
    base, err = PoseSimulator(_line()), PoseSimulator(_line(velocity_error=e))
    for pose in range(3):
        r0, r1 = _rows(base, pose), _rows(err, pose)
        # a faster wave may bring one more path into the record, a slower one drop one
        # (c x duration cuts the paths): compare the common ones
        keep = np.isin(r1["path_length"], r0["path_length"])
        kept = np.isin(r0["path_length"], r1["path_length"])
        assert np.array_equal(r0["path_length"][kept], r1["path_length"][keep])
        assert np.allclose(r1["time"][keep] / r0["time"][kept], 1.0 / (1.0 + e), rtol=1e-12, atol=0)
        assert np.all(r1["time"][~keep] <= base.time[-1])
        assert np.all(r0["path_length"][~kept] > err.max_length)
    assert err.file_attrs(0)["group_velocity"] == pytest.approx(C_T, rel=1e-12)
    assert err.synth.ranging_mode.c_group == pytest.approx(C_T * (1 + e), rel=1e-12)


def test_temperature_offset_uses_the_stated_coefficient() -> None:
    """c_true = c + DCT_DT dT (-0.35 m/s per K): times scale by c / c_true."""
    dt = 20.0
    c_true = C_T + em.DCT_DT * dt
    r0 = _rows(PoseSimulator(_line()), 1)
    r1 = _rows(PoseSimulator(_line(temperature_offset=dt)), 1)
    assert np.allclose(r1["time"] / r0["time"], C_T / c_true, rtol=1e-12, atol=0)


def test_placement_shifts_the_direct_signal_as_the_moved_positions_say() -> None:
    """Direct time = |rx_true - gen_true| / c, with the true offsets drawn from the
    per-dataset stream (2**31 - 1, 1); the dataset keeps the nominal offsets."""
    tol, seed = 0.002, 9
    s = _line(placement_tolerance=tol)
    sim = PoseSimulator(s)
    rows = _rows(sim, 0, seed)
    n = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(2**31 - 1, 1)))
    d = n.standard_normal((3, 2)) * tol
    gen = np.array(s.transducer.generator) + d[0]
    rxs = np.array(s.transducer.receivers) + d[1:]
    direct = rows["kind"] == "direct"
    for r in range(2):
        (t,) = rows["time"][direct & (rows["receiver"] == r)]
        assert t == pytest.approx(np.hypot(*(rxs[r] - gen)) / C_T, rel=1e-9)
    nominal = np.hypot(*(np.array(s.transducer.receivers[0]) - s.transducer.generator)) / C_T
    assert abs(rows["time"][direct & (rows["receiver"] == 0)][0] - nominal) > 1e-8
    assert np.array_equal(sim.receivers, np.array(s.transducer.receivers))
    # the same seed gives the same head; the noise stream is not touched
    assert np.array_equal(PoseSimulator(s).run_pose(0, seed).arrivals["time"], rows["time"])


def _straight(n: int = 41, step: float = 0.05) -> np.ndarray:
    x = 0.2 + step * np.arange(n)
    return np.column_stack([x, np.full(n, 0.5), np.zeros(n)])


def test_drift_is_zero_at_the_first_pose_and_spreads_as_sqrt_distance() -> None:
    """Position error std per coordinate = s sqrt(d) and heading error std = h sqrt(d)
    over 200 seeds, at d = 0.5, 1 and 2 m; zero at pose 0."""
    poses = _straight()
    e = scenarios.Errors(odometry_translation=0.003)
    h = scenarios.Errors(odometry_heading_deg=0.5)
    dp = np.array([em.odometry_drift(poses, e, seed=k) - poses for k in range(N_SEEDS)])
    dh = np.array([em.odometry_drift(poses, h, seed=k) - poses for k in range(N_SEEDS)])
    assert np.all(dp[:, 0] == 0) and np.all(dh[:, 0] == 0)
    assert np.all(dp[:, :, 2] == 0)  # translation noise leaves the heading alone
    for i in (10, 20, 40):
        dist = i * 0.05
        xy = dp[:, i, :2].ravel()
        assert np.std(xy) == pytest.approx(0.003 * np.sqrt(dist), rel=SPREAD_RTOL)
        assert np.std(dh[:, i, 2]) == pytest.approx(
            np.deg2rad(0.5) * np.sqrt(dist), rel=SPREAD_RTOL
        )


def test_wheel_scale_shrinks_the_true_path() -> None:
    """Odometry reporting (1 + s) x the distance: the true path is 1/(1 + s) as long."""
    poses = _straight()
    true = em.odometry_drift(poses, scenarios.Errors(odometry_scale=0.02), seed=0)
    assert true is not None
    assert np.allclose(true[:, 0] - 0.2, (poses[:, 0] - 0.2) / 1.02, rtol=0, atol=1e-12)
    assert np.array_equal(true[:, 1:], poses[:, 1:])


def test_drift_in_the_dataset(tmp_path: Path) -> None:
    """pose = believed (the path), truth/pose = true; the waves see the true pose."""
    s = _line(odometry_translation=0.01, odometry_heading_deg=1.0)
    path = simulate_dataset(s, tmp_path / "d.h5", seed=2, workers=1, progress=False)
    want = em.odometry_drift(scenarios.robot_poses(s.robot), s.errors, seed=2)
    assert want is not None
    with h5py.File(path) as f:
        assert np.array_equal(f["pose"][()], scenarios.robot_poses(s.robot))
        assert np.array_equal(f["truth/pose"][()], want)
        t = f["truth/arrivals"]
        kind, pose, order = t["kind"][()].astype(str), t["pose"][()], t["order"][()]
        times = t["time"][()]
        refl = t["reflectors"][()].astype(str)
        recv = t["receiver"][()]
    # the first-order echo of the bottom edge (y = 0) at pose 2, from the TRUE pose:
    # image of the generator in y = 0, then straight to the receiver
    x, y, h = want[2]
    for r, (ox, oy) in enumerate(s.transducer.receivers):
        rx = np.array([x + np.cos(h) * ox - np.sin(h) * oy, y + np.sin(h) * ox + np.cos(h) * oy])
        expect = np.hypot(rx[0] - x, rx[1] + y) / C_T
        sel = (kind == "reflection") & (pose == 2) & (order == 1) & (recv == r)
        assert np.min(np.abs(times[sel] - expect)) < 1e-12, refl[sel]
    believed = scenarios.robot_poses(s.robot)[2]
    assert abs(want[2, 1] - believed[1]) > 1e-4  # the drift is large enough to tell apart


def test_coupling_changes_amplitudes_only() -> None:
    """Times unchanged; every arrival of one A-scan scaled by one gain; the A-scan is that
    gain times the plain one (SNR 200 dB); gains have a std of coupling_db over poses."""
    db = 2.0
    s0 = _line()
    base, cpl = PoseSimulator(s0), PoseSimulator(_with(s0, coupling_db=db))
    for pose in range(3):
        p0, p1 = base.run_pose(pose, 4), cpl.run_pose(pose, 4)
        assert np.array_equal(p0.arrivals["time"], p1.arrivals["time"])
        g = em.coupling_gains(cpl.scenario.errors, seed=4, pose=pose, shape=(1, 2))
        assert g is not None
        for r in range(2):
            sel = p0.arrivals["receiver"] == r
            ratio = p1.arrivals["amplitude"][sel] / p0.arrivals["amplitude"][sel]
            assert np.allclose(ratio, g[0, r], rtol=1e-12)
            assert np.allclose(p1.ascan[0, r], g[0, r] * p0.ascan[0, r], rtol=0, atol=1e-5)
    gains = [
        em.coupling_gains(cpl.scenario.errors, seed=1, pose=i, shape=(3, 2)) for i in range(300)
    ]
    spread = np.std(20 * np.log10(np.array(gains)))
    assert spread == pytest.approx(db, rel=0.1)


def test_coherent_noise_is_the_same_in_every_ascan() -> None:
    """A-scan minus the plain one is one waveform, the same at every pose and receiver,
    with an RMS of 10^(level/20)."""
    level = -30.0
    s0 = _line()
    base, coh = PoseSimulator(s0), PoseSimulator(_with(s0, coherent_noise_db=level))
    diffs = np.array(
        [coh.run_pose(i, 6).ascan - base.run_pose(i, 6).ascan for i in range(3)]
    ).reshape(-1, len(base.time))
    assert np.max(np.abs(diffs - diffs[0])) < 1e-5  # float32 rounding of the sums
    assert np.sqrt(np.mean(diffs[0] ** 2)) == pytest.approx(10 ** (level / 20), rel=1e-3)
    other = PoseSimulator(_with(s0, coherent_noise_db=level))
    other.realise(7)
    assert not np.allclose(other.coherent, coh.coherent)  # a new seed, a new waveform


def test_sources_do_not_disturb_each_other() -> None:
    """Switching on coupling leaves the odometry realisation and the noise as they were."""
    poses = scenarios.robot_poses(_line().robot)
    a = em.odometry_drift(poses, scenarios.Errors(odometry_translation=0.01), seed=3)
    b = em.odometry_drift(
        poses, scenarios.Errors(odometry_translation=0.01, coupling_db=3.0), seed=3
    )
    assert a is not None and b is not None and np.array_equal(a, b)


def test_bad_errors_are_rejected() -> None:
    s = "paper-fea-plate-v1"
    for key, value, reason in [
        ("errors.coherent_noise_db", 10.0, "negative"),
        ("errors.odometry_translation", -0.001, "zero or positive"),
        ("errors.velocity_error", 0.5, "within"),
        ("errors.placement_tolerance", 0.05, "within"),
    ]:
        with pytest.raises(scenarios.ScenarioError, match=reason):
            scenarios.load(s, {key: value})
    with pytest.raises(scenarios.ScenarioError, match="did you mean 'coupling_db'"):
        scenarios.load(s, {"errors.coupling": 1.0})


def test_drift_off_the_plate_is_reported() -> None:
    """A true sensor position off the plate stops the simulation with the pose named."""
    s = _line(odometry_translation=1.0)
    with pytest.raises(SimulationInputError, match="off the plate"):
        PoseSimulator(s).run_pose(0, 0)
