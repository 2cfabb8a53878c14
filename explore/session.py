"""One robot on one simulated plate, driven pose by pose: sense, map, and the truth checks.

:class:`Session` joins :class:`gwsim.sensor.Sensor` (the simulator, which knows the true
pose) and :class:`ogm.online.OnlineMapper` (which sees the measurements alone). The
planner of :mod:`explore.planner` and the Gymnasium environment of :mod:`explore.env` read
only :attr:`Session.live` (the live map) and the believed poses; truth enters in two
places, both evaluation and not mapping:

- the crash rule: a move whose *true* position is off the plate, in a hole, or closer to
  an edge than ``clearance`` (the robot's footprint radius) is a crash; the episode ends
  there and the pose is not measured;
- coverage: the share of the plate's cells (on the live grid) that the live map knows
  (occupied or free), the reward of the environment and the stop rule of a coverage goal.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import NDArray

import scenarios
from gwcore.measurement import Measurement, measurements_dataset
from gwsim.errors import SimulationInputError
from gwsim.sensor import Sensor
from gwsim.simulate import PoseSimulator
from ogm.grid import GridSpec, occupancy_masks
from ogm.mapfile import OccupancyMap
from ogm.online import OnlineMapper, grid_around
from ogm.params import MappingParams
from scenarios import Scenario

__all__ = ["SessionParams", "Session", "default_clearance"]


def default_clearance(s: Scenario) -> float:
    """m, the robot's footprint radius when none is given: the farthest sensor (generator
    or receiver) from the pose, plus 1 cm."""
    offs = np.vstack([np.asarray(s.transducer.generator), np.asarray(s.transducer.receivers)])
    return float(np.hypot(offs[:, 0], offs[:, 1]).max()) + 0.01


@dataclass(frozen=True)
class SessionParams:
    """The grids and the footprint.

    Attributes
    ----------
    reach : float
        m, half-side of the square map grid about the believed start position (the grid
        is fixed up front; the plate outline is never used for it).
    extent : (x0, y0, x1, y1) or None
        m, an explicit map extent instead of ``reach``.
    plan_resolution : float
        m, cell size of the live grid the planner reads.
    clearance : float or None
        m, footprint radius; None = :func:`default_clearance`.
    model : str or None
        Inverse sensor model of the final map (None: the mapping default, "wall").
    live_no_echo_range : float or None
        m, how far the live map sweeps free a cone that heard no echo (None: as the
        map, ``z_max``); less keeps free space from leaking past edges the beams met
        obliquely.
    safety_margin : float
        m, what the planner keeps beyond the footprint from the occupied cells it knows
        (the map's edges are a cell or two off and end before the corners do).
    blind_range : float or None
        m, the range inside which the sensor does not hear an edge where it is: its echo
        merges with the direct signal and the transducers' ring-down, and is lost or
        reported centimetres short. Default 0.15: on the FEA plate's sensor an edge
        0.125 m behind the generator is heard at its range, one at 0.118 m is missed and
        one at 0.105 m is reported at 0.065 m (``tests/explore/test_blind_range.py``).
        The live map then keeps the cells vouched for as plate and the opaque
        reflectors' cells (:class:`ogm.online.OnlineMapper`, ``vouch_beyond``), which
        the planner's safety rules read; None: neither.
    live_shadowing : bool
        Shadow the live map's free sweeps behind the reflectors known so far (default
        False: the live map is then the batch cone map without shadowing, and an update
        costs a fifth; the final map is the batch map either way).
    """

    reach: float = 2.0
    extent: tuple[float, float, float, float] | None = None
    plan_resolution: float = 0.01
    clearance: float | None = None
    model: str | None = None
    safety_margin: float = 0.02
    live_no_echo_range: float | None = 0.25
    blind_range: float | None = 0.15
    live_shadowing: bool = False


@dataclass
class Session:
    """Sense and map one pose at a time (module docstring).

    Parameters
    ----------
    scenario : Scenario
    seed : int
        The simulation seed (:class:`gwsim.sensor.Sensor`).
    start : (3,) float or None
        Believed start pose; default the first pose of the scenario's path.
    params : SessionParams
    simulator : gwsim.simulate.PoseSimulator, optional
        One to reuse (:class:`gwsim.sensor.Sensor`).
    """

    scenario: Scenario
    seed: int = 0
    start: NDArray[np.float64] | None = None
    params: SessionParams = field(default_factory=SessionParams)
    simulator: PoseSimulator | None = None

    def __post_init__(self) -> None:
        s = self.scenario
        self.sensor = Sensor(s, seed=self.seed, simulator=self.simulator)
        if self.start is None:
            self.start = scenarios.robot_poses(s.robot)[0].copy()
        self.start = np.asarray(self.start, dtype=np.float64)
        self.clearance = (
            default_clearance(s) if self.params.clearance is None else self.params.clearance
        )
        self.plate = scenarios.plate_polygon(s.plate)
        self._boundary = self.plate.boundary
        self.measurements: list[Measurement] = []
        self.crashed = False
        self.crash_pose: NDArray[np.float64] | None = None
        self.timings: list[dict[str, float]] = []
        self.mapper: OnlineMapper | None = None

    # ---- the grids, made at the first measurement (they need the sensor's header) -------
    def _make_mapper(self, first: Measurement) -> None:
        ds = measurements_dataset(self.sensor.header, [first])
        overrides = {} if self.params.model is None else {"model": self.params.model}
        p = MappingParams.from_dataset(ds, **overrides)
        if self.params.extent is not None:
            box = self.params.extent
            grid = GridSpec.covering(*box, p.resolution)
        else:
            assert self.start is not None
            grid, box = grid_around(
                float(self.start[0]), float(self.start[1]), self.params.reach, p.resolution
            )
        p = MappingParams(**{**p.__dict__, "extent": tuple(box)})
        x0, y0, x1, y1 = grid.extent
        live = GridSpec.covering(x0, y0, x1, y1, self.params.plan_resolution)
        self.mapper = OnlineMapper(
            p, grid, self.sensor.header, live_grid=live,
            live_no_echo_range=self.params.live_no_echo_range,
            vouch_beyond=self.params.blind_range, live_shadowing=self.params.live_shadowing,
        )  # fmt: skip
        from eval.map_scores import Grid, polygon_mask

        self.plate_cells = polygon_mask(self.plate, Grid(live.origin, live.resolution, live.shape))

    @property
    def live(self) -> NDArray[np.float32]:
        """The live log-odds (the planner's map)."""
        assert self.mapper is not None
        return self.mapper.live

    @property
    def live_grid(self) -> GridSpec:
        assert self.mapper is not None
        return self.mapper.live_grid

    @property
    def poses(self) -> NDArray[np.float64]:
        """(n, 3) believed poses measured."""
        return np.array([m.pose for m in self.measurements]).reshape(-1, 3)

    @property
    def true_poses(self) -> NDArray[np.float64]:
        """(n, 3) true poses measured (truth: evaluation only)."""
        return np.array(
            [m.pose if m.true_pose is None else m.true_pose for m in self.measurements]
        ).reshape(-1, 3)

    def path_length(self) -> float:
        """m, length of the believed path driven between the measurements."""
        p = self.poses
        return float(np.hypot(*np.diff(p[:, :2], axis=0).T).sum()) if len(p) > 1 else 0.0

    def coverage(self) -> float:
        """Share of the plate's live-grid cells the live map knows (truth: evaluation)."""
        if self.mapper is None:
            return 0.0
        occ, free = occupancy_masks(self.live)
        n = int(self.plate_cells.sum())
        return float((self.plate_cells & (occ | free)).sum()) / n if n else math.nan

    def is_crash(self, true_xy: NDArray[np.float64]) -> bool:
        """True position off the plate, in a hole, or nearer an edge than the footprint."""
        x, y = float(true_xy[0]), float(true_xy[1])
        if not shapely.contains_xy(self.plate, x, y):
            return True
        return bool(self._boundary.distance(shapely.Point(x, y)) < self.clearance)

    def step(self, pose: NDArray[np.float64]) -> bool:
        """Drive to the believed ``pose``, sense and map. Returns False on a crash (the
        session is then over; the pose is not measured)."""
        if self.crashed:
            raise RuntimeError("the session crashed; start a new one")
        t0 = time.perf_counter()
        try:
            m = self.sensor.measure(np.asarray(pose, dtype=np.float64))
        except SimulationInputError:
            # a true sensor position off the plate: the robot left it
            self.crashed, self.crash_pose = True, np.asarray(pose, dtype=np.float64)
            return False
        true = m.pose if m.true_pose is None else m.true_pose
        if self.is_crash(true[:2]):
            self.crashed, self.crash_pose = True, np.asarray(true, dtype=np.float64)
            return False
        t1 = time.perf_counter()
        if self.mapper is None:
            self._make_mapper(m)
        assert self.mapper is not None
        self.mapper.update(m)
        t2 = time.perf_counter()
        self.measurements.append(m)
        self.timings.append({"sense": t1 - t0, "update": t2 - t1})
        return True

    def final_map(self, dataset_path: str | None = None) -> OccupancyMap:
        """The batch-equal map of every measurement (:attr:`ogm.online.OnlineMapper.map`),
        naming ``dataset_path`` as its source when given."""
        import dataclasses
        import os

        from ogm.dataset import sha256_of

        assert self.mapper is not None
        m = self.mapper.map
        if dataset_path is not None:
            m = dataclasses.replace(
                m,
                source_dataset=os.path.abspath(dataset_path),
                source_sha256=sha256_of(dataset_path),
            )
        return m
