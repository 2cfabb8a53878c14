"""Frontier exploration of a simulated plate: plan, move, sense, update, until no frontier
is worth a move or the pose budget is spent (``gwogm explore``).

Each step: the planner (:mod:`explore.planner`) reads the live map and the believed pose
and gives the next believed pose (``step`` m along the shortest traversable path to its
goal); the session (:mod:`explore.session`) drives there, senses and maps. The run ends
when the planner finds no candidate worth a move (``stop = "done"``), the budget is
spent (``"budget"``), or a crash (``"crash"``). :func:`write_run` writes an ordinary
dataset of the measurements (``gwogm map`` and ``gwogm score`` read it), the batch-equal
map, the path, the frame strip and a summary.
"""

from __future__ import annotations

import csv
import json
import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gwcore.atomic import atomic_path
from gwcore.errors import InputError
from gwcore.measurement import write_measurements
from ogm.grid import classify
from scenarios import Scenario

from .planner import PLANNERS, Frontier, Planner, PlanParams
from .session import Session, SessionParams

__all__ = ["ExploreParams", "ExploreRun", "explore", "write_run"]


@dataclass(frozen=True)
class ExploreParams:
    """Settings of one exploration.

    Attributes
    ----------
    planner : one of :data:`explore.planner.PLANNERS`
    budget : int
        Most poses measured (the start included).
    step : float or None
        m between measurements; None = the scenario's ``robot.step``.
    min_gain : float
        m^2 of unknown area a move must promise (:class:`explore.planner.PlanParams`).
    session : SessionParams
        Grids, footprint and map model.
    frames : int
        Frames of the strip.
    wall_every : int
        Poses between two refits of the mapper's walls, which the planner then takes as
        obstacles beside the opaque reflectors' cells (0, the default: never; the
        opaque cells already hold every edge heard, and a refit costs the wall
        model's fit of every echo so far).
    standoff : float or None
        m, how far the robot's centre keeps from every opaque reflector it has heard
        (plus the session's ``safety_margin``), if more than its footprint; None = the
        session's ``blind_range``: a wall kept outside the blind zone keeps being heard
        as the robot moves along it, so its whole length gets mapped before the robot
        could come near a part of it that was never heard.
    vouched_radius : float or None
        m, every cell this near a position the robot drives to must be vouched for as
        plate (:attr:`ogm.online.OnlineMapper.vouched`, or the footprint of a pose
        driven to); None: no such rule. Default 0.03.
    start_radius : float or None
        m, radius of plate taken as known about the start pose (where the robot was
        placed, the operator's promise); None = the session's ``blind_range``.
    candidates_anywhere : bool
        Candidates are every reachable traversable cell (True, default: a pose whose
        beams would see unknown cells, however far the frontier lies from where the
        robot can stand) or only those facing a frontier (False).
    gain_reach : float
        m, range of the gain estimate (default 0.25).
    unknown_clearance : float
        m, how far the centre keeps from unknown cells (default 0.015).
    max_candidates : int
        Most candidates whose gain is computed per plan.
    wall_ends : bool
        When no frontier is worth a move, drive to views of the walls found so far
        beyond their open ends (:meth:`explore.planner.Planner.wall_end_plan`), until
        none is left (default True): coverage does not need them, the map's walls do.
    wall_ends_every : int
        Poses between two refits of the walls in that phase.
    taut : bool
        Drive along the shortest grid path pulled taut (string pulling: straight lines
        through the cells the path may use) rather than cell by cell (default True).
    """

    planner: str = "frontier"
    budget: int = 400
    step: float | None = None
    min_gain: float = 0.004
    session: SessionParams = field(default_factory=SessionParams)
    frames: int = 6
    wall_every: int = 0
    standoff: float | None = None
    vouched_radius: float | None = 0.03
    start_radius: float | None = None
    candidates_anywhere: bool = True
    gain_reach: float = 0.25
    unknown_clearance: float = 0.015
    max_candidates: int = 300
    wall_ends: bool = True
    taut: bool = True
    wall_ends_every: int = 3


@dataclass
class ExploreRun:
    """What an exploration did: the session (measurements, maps), why it stopped, the
    frontier clusters left, per-step coverage and times, and the frames."""

    session: Session
    params: ExploreParams
    stop: str
    frontiers: list[Frontier]
    coverage: list[float]
    plan_times: list[float]
    frames: list[tuple[int, NDArray[np.int8]]]

    def summary(self) -> dict[str, Any]:
        """The JSON summary (``explore.json``)."""
        s = self.session
        steps = [
            1e3 * (t["sense"] + t["update"] + p)
            for t, p in zip(s.timings, self.plan_times, strict=False)
        ]
        med = lambda v: float(np.median(v)) if v else math.nan  # noqa: E731
        return {
            "scenario_id": s.scenario.id,
            "seed": s.seed,
            "planner": self.params.planner,
            "poses": len(s.measurements),
            "stop": self.stop,
            "crashed": s.crashed,
            "crash_pose": None if s.crash_pose is None else s.crash_pose.tolist(),
            "path_length_m": s.path_length(),
            "live_coverage": self.coverage[-1] if self.coverage else math.nan,
            "coverage_trace": self.coverage,
            "clearance_m": s.clearance,
            "ms_per_step": {
                "sense": med([1e3 * t["sense"] for t in s.timings]),
                "update": med([1e3 * t["update"] for t in s.timings]),
                "plan": med([1e3 * p for p in self.plan_times]),
                "total": med(steps),
            },
            "unexplored_frontiers": [asdict(f) for f in self.frontiers],
            "params": {
                "budget": self.params.budget,
                "step": self.params.step,
                "min_gain": self.params.min_gain,
                **asdict(self.params.session),
            },
        }


def _plan_params(s: Scenario, session: Session, p: ExploreParams) -> PlanParams:
    assert session.mapper is not None and session.mapper.params is not None
    mp = session.mapper.params
    assert mp.beta is not None
    heading = float(session.start[2]) if session.start is not None else 0.0
    blind = session.params.blind_range or 0.0
    standoff = blind if p.standoff is None else p.standoff
    return PlanParams(
        clearance=max(session.clearance, standoff) + session.params.safety_margin,
        step=p.step if p.step is not None else float(s.robot.step),
        heading=heading,
        arrangements=tuple(float(a) for a in np.deg2rad(s.robot.arrangements_deg)),
        beta=float(mp.beta),
        # what one pose can reveal of unknown cells: a cone without an echo sweeps the
        # live map free this far (an echo, beyond, is not foreseen)
        reach=min(float(mp.z_max), p.gain_reach),
        min_gain=p.min_gain,
        unknown_clearance=p.unknown_clearance,
        footprint=session.clearance,
        vouched_radius=p.vouched_radius if session.params.blind_range is not None else None,
        start_radius=(blind or None) if p.start_radius is None else p.start_radius,
        candidates_anywhere=p.candidates_anywhere,
        taut=p.taut,
        max_candidates=p.max_candidates,
    )


def explore(
    scenario: Scenario,
    *,
    seed: int = 0,
    params: ExploreParams | None = None,
    start: NDArray[np.float64] | None = None,
    progress: Any = None,
) -> ExploreRun:
    """Explore ``scenario``'s plate from ``start`` (default the first pose of its path).

    ``progress``: a callable taking (poses, coverage) after each step, or None.

    Raises
    ------
    InputError
        An unknown planner, a budget below 1.
    """
    p = params or ExploreParams()
    if p.planner not in PLANNERS:
        raise InputError(f"planner must be one of {', '.join(PLANNERS)}, got {p.planner!r}")
    if p.budget < 1:
        raise InputError(f"budget must be at least 1 pose, got {p.budget}")
    session = Session(scenario, seed=seed, start=start, params=p.session)
    assert session.start is not None
    coverage: list[float] = []
    plan_times: list[float] = []
    snaps: list[NDArray[np.int8]] = []
    frontiers: list[Frontier] = []
    stop = "budget"
    pose = session.start.copy()
    planner: Planner | None = None
    walls: NDArray[np.float64] | None = None
    ending = False  # the second phase: views of the walls' open ends
    while True:
        if not session.step(pose):
            stop = "crash"
            break
        if planner is None:
            planner = Planner(
                p.planner, session.live_grid, _plan_params(scenario, session, p), seed
            )
        planner.visit(pose)
        coverage.append(session.coverage())
        snaps.append(classify(session.live))
        if progress is not None:
            progress(len(session.measurements), coverage[-1])
        if len(session.measurements) >= p.budget:
            break
        t0 = time.perf_counter()
        assert session.mapper is not None
        n = len(session.measurements)
        if p.wall_every > 0 and (walls is None or n % p.wall_every == 0):
            walls = session.mapper.wall_segments()
        plan = None if ending else planner.plan(session.live, pose, walls, *_sure_layers(session))
        if p.wall_ends and (plan is None or plan.pose is None):
            # no frontier worth a move: view the walls beyond their open ends
            if not ending or n % p.wall_ends_every == 0 or walls is None:
                walls = session.mapper.wall_segments()
            ending = True
            plan = planner.wall_end_plan(
                session.live, pose, walls, session.poses, *_sure_layers(session)
            )
        assert plan is not None
        plan_times.append(time.perf_counter() - t0)
        if plan.pose is None:
            stop = f"done: {plan.reason}"
            break
        pose = plan.pose
    if planner is not None and session.mapper is not None:
        cand = _reachable_candidates(planner, session, pose, walls)
        frontiers, _ = planner.frontiers(planner.layers(session.live, walls), cand)
    k = max(1, p.frames)
    idx = sorted({int(round(i)) for i in np.linspace(0, len(snaps) - 1, k)}) if snaps else []
    return ExploreRun(
        session, p, stop, frontiers, coverage, plan_times, [(i, snaps[i]) for i in idx]
    )


def _sure_layers(
    session: Session,
) -> tuple[NDArray[np.bool_] | None, NDArray[np.bool_] | None]:
    """The vouched-for cells and the opaque reflectors' cells of the session's mapper,
    or (None, None) when it keeps neither (no ``blind_range``)."""
    m = session.mapper
    assert m is not None
    if m.vouch is None:
        return None, None
    return m.vouched, m.opaque


def _reachable_candidates(
    planner: Planner,
    session: Session,
    pose: NDArray[np.float64],
    walls: NDArray[np.float64] | None,
) -> NDArray[np.bool_]:
    """Cells a frontier could be sensed from that the robot can reach (for the report
    of the frontiers left: a cluster without one is unreachable)."""
    L = planner.layers(session.live, walls, *_sure_layers(session))
    paths = planner.paths(L, pose)
    if paths is None:
        return np.zeros(planner.grid.shape, dtype=bool)
    return L["candidate_zone"] & np.isfinite(paths.cost) & (paths.cost > 0)


def _write_path_csv(run: ExploreRun, path: Path) -> None:
    s = run.session
    believed, true = s.poses, s.true_poses
    with atomic_path(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["pose", "x_m", "y_m", "heading_rad", "true_x_m", "true_y_m",
                    "true_heading_rad", "live_coverage"])  # fmt: skip
        for i, (b, t) in enumerate(zip(believed, true, strict=True)):
            w.writerow([i, *(repr(float(v)) for v in b), *(repr(float(v)) for v in t),
                        repr(run.coverage[i])])  # fmt: skip


def write_run(run: ExploreRun, outdir: str | os.PathLike[str]) -> dict[str, Path]:
    """Write ``data.h5`` (the dataset of the measurements), ``map.h5`` and ``map.png``
    (the batch-equal map), ``path.csv``, ``frames.png`` (the live map growing, path
    drawn) and ``explore.json`` (the summary) into ``outdir``; returns name -> path."""
    from ogm.mapfile import write_map
    from ogm.plots import write_png

    from .plots import write_frames

    s = run.session
    if not s.measurements:
        raise InputError("the exploration measured no pose (it crashed at the start)")
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    files = {k: out / v for k, v in [("data", "data.h5"), ("map", "map.h5"),
             ("map_png", "map.png"), ("path", "path.csv"), ("frames", "frames.png"),
             ("summary", "explore.json")]}  # fmt: skip
    files["data"].unlink(missing_ok=True)
    write_measurements(files["data"], s.sensor.header, s.measurements)
    omap = s.final_map(str(files["data"]))
    write_map(omap, files["map"])
    write_png(omap, files["map_png"])
    _write_path_csv(run, files["path"])
    write_frames(run.frames, s.live_grid, s.poses, files["frames"])
    with atomic_path(files["summary"]) as tmp:
        Path(tmp).write_text(json.dumps(run.summary(), indent=1) + "\n", encoding="utf-8")
    return files
