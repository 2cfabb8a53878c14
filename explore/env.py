"""Gymnasium environments of plate mapping (the optional extra ``[gym]``).

Importing this module registers two ids (gymnasium >= 1.0):

- ``gwogm/PlateMapping-v0``: discrete moves, ``Discrete(4)``: 0 forward ``step`` m along
  the heading, 1 back ``step`` m, 2 turn left by ``turn_deg``, 3 turn right (a turn
  senses again where the robot stands);
- ``gwogm/PlateMappingWaypoint-v0``: a continuous waypoint, ``Box(-1, 1, (2,))``: the
  robot drives to its believed position plus ``max_move * (a0, a1)`` m (world frame,
  heading kept) and senses there.

Observation: ``{"map": (ny, nx) float32, "pose": (3,) float32}``: the live map of
:class:`ogm.online.OnlineMapper` (log-odds, or with ``obs="trinary"`` 1 occupied /
0 free / -1 unknown), block-averaged by ``downsample`` cells first, and the believed
pose (x m, y m, heading rad). Nothing of the truth is observed.

Reward: the plate area newly known by the live map (m^2: plate cells occupied or free
after the step less before, times the cell area; truth is used here, as a reward, not
for mapping) times ``area_reward`` (default 1 per m^2), minus ``step_cost``. An episode
terminates at a crash (the true position off the plate or nearer an edge than the
footprint; reward ``crash_reward``, default -1, ``info["crashed"]``), or when coverage
reaches ``coverage_goal``; it is truncated at ``max_poses`` poses. ``reset(seed=...)``
seeds the simulation (the sensor's noise and odometry), so the same seed and the same
actions give the same episode.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

import scenarios
from gwcore.frames import wrap_angle
from ogm.grid import classify

from .session import Session, SessionParams

__all__ = ["PlateMappingEnv", "ENV_IDS"]

#: The registered ids.
ENV_IDS = ("gwogm/PlateMapping-v0", "gwogm/PlateMappingWaypoint-v0")


class PlateMappingEnv(gym.Env[Any, Any]):
    """Map a simulated plate by moving a guided-wave crawler (module docstring).

    Parameters
    ----------
    scenario : str or Scenario
        Built-in id, TOML path or a loaded scenario.
    action : {"discrete", "waypoint"}
    overrides : dict, optional
        Scenario ``--set`` overrides.
    max_poses : int
        Poses per episode (the start included) before truncation.
    coverage_goal : float
        Coverage that ends the episode.
    obs : {"log_odds", "trinary"}
    downsample : int
        Cells of the live map per observation cell along each axis.
    step : float or None
        m of a discrete move (default the scenario's ``robot.step``).
    turn_deg : float
        Degrees of a discrete turn.
    max_move : float
        m, the largest waypoint move along each axis.
    area_reward, step_cost, crash_reward : float
        Reward per m^2 newly covered, cost per step, reward of a crash.
    session : SessionParams, optional
        Grids and footprint (default ``reach`` 1.5 m, planning cells 2 cm).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        scenario: Any = "paper-fea-plate-v1",
        *,
        action: str = "discrete",
        overrides: dict[str, Any] | None = None,
        max_poses: int = 200,
        coverage_goal: float = 0.95,
        obs: str = "log_odds",
        downsample: int = 1,
        step: float | None = None,
        turn_deg: float = 45.0,
        max_move: float = 0.05,
        area_reward: float = 1.0,
        step_cost: float = 0.0,
        crash_reward: float = -1.0,
        session: SessionParams | None = None,
    ) -> None:
        if action not in ("discrete", "waypoint"):
            raise ValueError(f"action must be 'discrete' or 'waypoint', got {action!r}")
        if obs not in ("log_odds", "trinary"):
            raise ValueError(f"obs must be 'log_odds' or 'trinary', got {obs!r}")
        if downsample < 1 or max_poses < 1:
            raise ValueError("downsample and max_poses must be at least 1")
        self.scenario = (
            scenarios.load(scenario, dict(overrides or {}))
            if isinstance(scenario, str)
            else scenario
        )
        self.kind, self.obs_kind, self.k = action, obs, int(downsample)
        self.max_poses, self.coverage_goal = int(max_poses), float(coverage_goal)
        self.step_len = float(step if step is not None else self.scenario.robot.step)
        self.turn = math.radians(turn_deg)
        self.max_move = float(max_move)
        self.area_reward, self.step_cost = float(area_reward), float(step_cost)
        self.crash_reward = float(crash_reward)
        self.session_params = session or SessionParams(reach=1.5, plan_resolution=0.02)
        self._session: Session | None = None
        from gwsim.simulate import PoseSimulator

        self._simulator = PoseSimulator(self.scenario)  # reused by every episode
        # the grid is fixed by the start pose and reach: made once to size the spaces
        probe = self._new_session(0)
        ny, nx = probe.live_grid.shape
        self._shape = (ny // self.k, nx // self.k)
        lo, hi = (-1.0, 1.0) if obs == "trinary" else (-100.0, 100.0)
        x0, y0, x1, y1 = probe.live_grid.extent
        self._pose_space = spaces.Box(
            np.array([x0, y0, -math.pi], dtype=np.float32),
            np.array([x1, y1, math.pi], dtype=np.float32),
            dtype=np.float32,
        )
        self.observation_space = spaces.Dict(
            {"map": spaces.Box(lo, hi, self._shape, dtype=np.float32), "pose": self._pose_space}
        )
        self.action_space: spaces.Space[Any] = (
            spaces.Discrete(4)
            if action == "discrete"
            else spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        )

    def _new_session(self, seed: int) -> Session:
        s = Session(self.scenario, seed=seed, params=self.session_params, simulator=self._simulator)
        assert s.start is not None
        if not s.step(s.start):
            raise ValueError("the start pose of the scenario is a crash")
        return s

    # ---- observation --------------------------------------------------------------------
    def _obs(self) -> dict[str, NDArray[np.float32]]:
        assert self._session is not None
        lo = self._session.live
        ny, nx = self._shape
        k = self.k
        block = lo[: ny * k, : nx * k].reshape(ny, k, nx, k).mean(axis=(1, 3))
        m = classify(block).astype(np.float32) if self.obs_kind == "trinary" else block
        m = np.clip(m, -100.0, 100.0).astype(np.float32)
        x0, y0, x1, y1 = self._session.live_grid.extent
        pose = np.array(
            [min(max(self._pose[0], x0), x1), min(max(self._pose[1], y0), y1),
             float(wrap_angle(np.asarray(self._pose[2])))], dtype=np.float32,
        )  # fmt: skip
        return {"map": m, "pose": np.clip(pose, self._pose_space.low,
                                          self._pose_space.high)}  # fmt: skip

    def _info(self) -> dict[str, Any]:
        assert self._session is not None
        s = self._session
        return {
            "coverage": self._coverage,
            "crashed": s.crashed,
            "poses": len(s.measurements),
            "path_length": s.path_length(),
        }

    def _covered_area(self) -> float:
        assert self._session is not None
        res = self._session.live_grid.resolution
        return self._session.coverage() * float(self._session.plate_cells.sum()) * res**2

    # ---- the API ------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, NDArray[np.float32]], dict[str, Any]]:
        super().reset(seed=seed)
        sim_seed = int(self.np_random.integers(0, 2**31 - 1))
        self._session = self._new_session(sim_seed)
        assert self._session.start is not None
        self._pose = self._session.start.copy()
        self._coverage = self._session.coverage()
        self._area = self._covered_area()
        return self._obs(), self._info()

    def _target(self, action: Any) -> NDArray[np.float64]:
        x, y, h = (float(v) for v in self._pose)
        if self.kind == "discrete":
            a = int(action)
            if a == 0:
                return np.array(
                    [x + self.step_len * math.cos(h), y + self.step_len * math.sin(h), h]
                )
            if a == 1:
                return np.array(
                    [x - self.step_len * math.cos(h), y - self.step_len * math.sin(h), h]
                )
            return np.array([x, y, h + (self.turn if a == 2 else -self.turn)])
        d = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0) * self.max_move
        return np.array([x + d[0], y + d[1], h])

    def step(
        self, action: Any
    ) -> tuple[dict[str, NDArray[np.float32]], float, bool, bool, dict[str, Any]]:
        if self._session is None:
            raise RuntimeError("call reset() before step()")
        s = self._session
        target = self._target(action)
        if not s.step(target):
            info = self._info()
            return self._obs(), self.crash_reward, True, False, info
        self._pose = target
        self._coverage = s.coverage()
        area = self._covered_area()
        reward = (area - self._area) * self.area_reward - self.step_cost
        self._area = area
        terminated = self._coverage >= self.coverage_goal
        truncated = (not terminated) and len(s.measurements) >= self.max_poses
        return self._obs(), float(reward), bool(terminated), bool(truncated), self._info()


def _register() -> None:
    for env_id, action in zip(ENV_IDS, ("discrete", "waypoint"), strict=True):
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="explore.env:PlateMappingEnv",
                         kwargs={"action": action})  # fmt: skip


_register()
