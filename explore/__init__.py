"""Closed-loop mapping on simulated plates: sensing on demand, frontier exploration and a
Gymnasium environment (docs/exploration.md).

``explore`` sits on top of ``gwsim`` (the sensor, which knows the truth) and ``ogm`` (the
online mapper, which does not), as ``eval`` does; the planners read only the live map and
the believed poses.

>>> import scenarios, explore                                          # doctest: +SKIP
>>> run = explore.explore(scenarios.load("paper-fea-plate-v1"))         # doctest: +SKIP
>>> explore.write_run(run, "runs/explore")                              # doctest: +SKIP
"""

from __future__ import annotations

from .loop import ExploreParams, ExploreRun, explore, write_run
from .planner import PLANNERS, Planner, PlanParams
from .session import Session, SessionParams

__all__ = [
    "PLANNERS",
    "ExploreParams",
    "ExploreRun",
    "PlanParams",
    "Planner",
    "Session",
    "SessionParams",
    "explore",
    "write_run",
]
