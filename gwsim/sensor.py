"""Sensing on demand: the A-scans at whatever pose a planner drives the robot to.

``Sensor(scenario, seed=...)`` simulates one pose at a time with the batch simulator's
physics (:class:`gwsim.simulate.PoseSimulator`, nothing duplicated). The pose given to
:meth:`Sensor.measure` is the *believed* pose, the one the odometry reports after the
move, exactly as the scenario's path is the believed pose of a batch dataset; the waves
are excited at the *true* pose, which the scenario's odometry error model
(:func:`gwsim.errors_model.odometry_drift`) derives from the sequence of believed poses.
Without odometry errors the two are the same.

Determinism: measurement i draws its noise from ``SeedSequence(seed, spawn_key=(i,))``
and the odometry drift draws row i of the same stream as the batch model, so the same
seed and the same sequence of poses give bit-identical measurements, and measuring the
scenario's own path gives the A-scans of ``simulate_dataset`` bit for bit
(``tests/gwsim/test_sensor.py``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
import shapely
from numpy.typing import NDArray

import scenarios
from gwcore.dataset_file import DatasetContent
from gwcore.measurement import Measurement
from scenarios import Scenario

from . import errors_model
from .errors import SimulationInputError
from .simulate import PoseSimulator

__all__ = ["Sensor"]


class _State(NamedTuple):
    """The odometry's state after a pose: the stream's position, the first and last
    believed poses, the heading error (rad) and the sum of the true steps (m)."""

    bits: Mapping[str, Any]
    first: NDArray[np.float64] | None
    last: NDArray[np.float64] | None
    eh: float
    total: NDArray[np.float64]


class _Odometry:
    """The odometry drift of :func:`gwsim.errors_model.odometry_drift`, one pose at a
    time: the same draws, the same sums in the same order."""

    def __init__(self, e: scenarios.Errors, seed: int) -> None:
        self.st = e.odometry_translation
        self.sh = float(np.deg2rad(e.odometry_heading_deg))
        self.scale = e.odometry_scale
        self.on = not (self.st == 0 and self.sh == 0 and self.scale == 0)
        self.rng = np.random.default_rng(
            np.random.SeedSequence(
                seed, spawn_key=(errors_model.DATASET_STREAM, int(errors_model.Stream.ODOMETRY))
            )
        )
        self.first: NDArray[np.float64] | None = None
        self.last: NDArray[np.float64] | None = None
        self.eh = 0.0  # heading error of the last pose, rad
        self.sum = np.zeros(2)  # sum of the true steps, m

    def true_pose(self, believed: NDArray[np.float64]) -> tuple[NDArray[np.float64] | None, _State]:
        """The true pose of the next believed pose (None without drift) and the state
        after it, which :meth:`commit` makes current (so that a refused move changes
        nothing)."""
        state = _State(self.rng.bit_generator.state, self.first, self.last, self.eh, self.sum)
        if not self.on:
            return None, state
        rng = np.random.default_rng()
        rng.bit_generator.state = self.rng.bit_generator.state
        n = rng.standard_normal(3)
        if self.last is None:
            first = believed.copy()
            return first, _State(rng.bit_generator.state, first, first, self.eh, self.sum)
        assert self.first is not None
        db = believed[:2] - self.last[:2]
        root = np.sqrt(np.hypot(db[0], db[1]))
        c, s = np.cos(self.eh), np.sin(self.eh)
        turned = np.array([c * db[0] - s * db[1], s * db[0] + c * db[1]])
        step = turned / (1.0 + self.scale) + self.st * root * n[:2]
        total = self.sum + step
        eh = self.eh + self.sh * root * n[2]
        out = np.empty(3)
        out[:2] = self.first[:2] + total
        out[2] = believed[2] + eh
        return out, _State(rng.bit_generator.state, self.first, believed.copy(), eh, total)

    def commit(self, state: _State) -> None:
        self.rng.bit_generator.state = state.bits
        self.first, self.last = state.first, state.last
        self.eh, self.sum = state.eh, state.total


class Sensor:
    """The robot's sensor on one simulated plate: :meth:`measure` a pose, get its A-scans.

    Parameters
    ----------
    scenario : Scenario
        Plate, transducer, acquisition, noise and ``[errors]``; its ``[robot]`` path is
        not used (the poses come from :meth:`measure`), its arrangements are.
    seed : int
        Base seed (as ``gwogm simulate --seed``).
    simulator : PoseSimulator, optional
        A :class:`gwsim.simulate.PoseSimulator` of the same scenario to reuse (building
        one takes most of a second); the sensor takes it over until the next sensor does.

    Attributes
    ----------
    header : DatasetContent
        The constants of every measurement (time axis, arrangements, offsets, excitation,
        reference echo, reflector truth, root attributes); with
        :func:`gwcore.measurement.write_measurements` it makes the dataset file.
    """

    def __init__(
        self, scenario: Scenario, *, seed: int = 0, simulator: PoseSimulator | None = None
    ) -> None:
        if seed < 0:
            raise SimulationInputError(f"seed must be a non-negative integer, got {seed}")
        if simulator is not None and simulator.scenario is not scenario:
            raise SimulationInputError("the simulator given was built for another scenario")
        self.scenario = scenario
        self.seed = int(seed)
        sim = PoseSimulator(scenario) if simulator is None else simulator
        e = scenario.errors
        sim.true_generator, sim.true_receivers = errors_model.placement_offsets(
            sim.generator, sim.receivers, e, seed=self.seed
        )
        sim.coherent = errors_model.coherent_waveform(
            e, sim.synth.excitation, len(sim.time), seed=self.seed
        )
        sim._realised = self.seed  # the per-dataset draws above stand for realise()
        self._sim = sim
        self._odometry = _Odometry(e, self.seed)
        self._believed: list[NDArray[np.float64]] = []
        self._true: list[NDArray[np.float64]] = []
        self._inner = scenarios.plate_polygon(scenario.plate).buffer(-scenarios.EDGE_CLEARANCE)
        content = sim.dataset_content(self.seed)
        self.header: DatasetContent = DatasetContent(
            attrs=content.attrs,
            time=content.time,
            pose=np.zeros((0, 3)),
            arrangement=content.arrangement,
            receiver_offset=content.receiver_offset,
            generator_offset=content.generator_offset,
            excitation=content.excitation,
            reference=content.reference,
            reflectors=content.reflectors,
        )

    @property
    def count(self) -> int:
        """Measurements taken so far."""
        return len(self._believed)

    @property
    def true_poses(self) -> NDArray[np.float64]:
        """(n, 3) true poses of the measurements so far (the believed ones without
        odometry errors)."""
        return np.array(self._true, dtype=np.float64).reshape(-1, 3)

    def _check_on_plate(self, index: int, true: NDArray[np.float64]) -> None:
        sim = self._sim
        offsets = [sim.true_generator, *sim.true_receivers]
        pos = np.array(
            [scenarios.sensor_positions(true[None, :], sim.arrangements, tuple(o)) for o in offsets]
        ).reshape(-1, 2)
        inside = shapely.contains_xy(self._inner, pos[:, 0], pos[:, 1])
        if not inside.all():
            x, y = pos[int(np.argmin(inside))]
            raise SimulationInputError(
                f"measurement {index}: a sensor of the true pose ({true[0]:.3f}, "
                f"{true[1]:.3f}) m is at ({x:.3f}, {y:.3f}) m, off the plate or in a hole"
            )

    def measure(self, pose: NDArray[np.float64] | tuple[float, float, float]) -> Measurement:
        """Move to the believed ``pose`` (x m, y m, heading rad) and sense.

        Returns
        -------
        Measurement
            Index = measurements before this one; A-scans at the true pose; the believed
            pose; the true pose when the scenario has odometry errors.

        Raises
        ------
        SimulationInputError
            The pose is not 3 finite numbers, or a true sensor position is off the plate
            (a crash the caller should have avoided).
        """
        p = np.asarray(pose, dtype=np.float64).reshape(-1)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise SimulationInputError(f"pose must be 3 finite numbers (x, y, heading), got {pose}")
        index = self.count
        true, state = self._odometry.true_pose(p)
        t = p if true is None else true
        self._check_on_plate(index, t)  # a refused move leaves the sensor as it was
        self._odometry.commit(state)
        self._believed.append(p.copy())
        self._true.append(t.copy())
        sim = self._sim
        sim.poses = np.array(self._believed)
        sim.true_poses = None if true is None else np.array(self._true)
        res = sim.run_pose(index, self.seed)
        return Measurement(
            index=index, pose=p.copy(), ascan=res.ascan, true_pose=true, arrivals=res.arrivals
        )
