"""One exploration step (sense + update + plan) on the FEA plate at 1 mm, against the
batch simulator's time per pose (section ``explore`` of ``benchmarks.run``).

    .venv/bin/python -m benchmarks.run explore
    .venv/bin/python -m benchmarks.explore_step [--budget N] [--planner P] [--repeats R]

Whole processes, alternating: ``gwogm explore paper-fea-plate-v1 --budget N`` (its
``explore.json`` gives the medians of each step's sense, update and plan times) and its
peer ``gwogm simulate paper-fea-plate-v1 --workers 1``, whose wall time over its poses is
what a pose costs in a batch run, start-up included. Medians over the repeats. Not part
of ``make test``.
"""

from __future__ import annotations

import argparse
import json
import statistics
from typing import Any

from ._data import scratch
from ._util import alternate, checked, gwogm, run_child

SCENARIO = "paper-fea-plate-v1"
BUDGET = 400
REPEATS = 3


def run(
    *, quick: bool = False, budget: int = BUDGET, planner: str = "frontier",
    repeats: int | None = None,
) -> dict[str, Any]:  # fmt: skip
    import scenarios

    n = 1 if quick else (REPEATS if repeats is None else repeats)
    tmp = scratch() / "explore"
    tmp.mkdir(parents=True, exist_ok=True)
    poses = len(scenarios.robot_poses(scenarios.load(SCENARIO).robot))
    explore = [gwogm(), "explore", SCENARIO, "-o", str(tmp / "run"), "--budget", str(budget),
               "--planner", planner, "--quiet"]  # fmt: skip
    data = tmp / "batch.h5"
    simulate = [gwogm(), "simulate", SCENARIO, "-o", str(data), "--workers", "1", "--quiet"]

    def explore_once() -> tuple[dict[str, float], float]:
        r = checked(run_child(explore), "gwogm explore")
        summary = json.loads((tmp / "run" / "explore.json").read_text("utf-8"))
        return summary["ms_per_step"], r.wall_s / summary["poses"]

    def simulate_once() -> float:
        data.unlink(missing_ok=True)
        return checked(run_child(simulate), "gwogm simulate").wall_s / poses

    # the warm-up pair fills the numba cache, untimed
    explored, batch = alternate(explore_once, simulate_once, repeats=n)
    steps = [e[0] for e in explored]
    walls = [e[1] for e in explored]
    med = lambda k: statistics.median(s[k] for s in steps)  # noqa: E731
    row: dict[str, Any] = {
        "command": f"gwogm explore {SCENARIO} -o DIR --budget {budget} --planner {planner}",
        "peer": f"gwogm simulate {SCENARIO} -o DATA.h5 --workers 1 ({poses} poses)",
        "step_ms": med("total"),
        "sense_ms": med("sense"),
        "update_ms": med("update"),
        "plan_ms": med("plan"),
        "explore_wall_ms_per_pose": 1e3 * statistics.median(walls),
        "batch_ms_per_pose": 1e3 * statistics.median(batch),
        "repeats": n,
    }
    row["sense_over_batch"] = row["sense_ms"] / row["batch_ms_per_pose"]
    print(
        f"  explore: step {row['step_ms']:.0f} ms (sense {row['sense_ms']:.0f} + update "
        f"{row['update_ms']:.0f} + plan {row['plan_ms']:.0f}); batch simulate "
        f"{row['batch_ms_per_pose']:.0f} ms per pose",
        flush=True,
    )
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=int, default=BUDGET)
    ap.add_argument("--planner", default="frontier")
    ap.add_argument("--repeats", type=int, default=REPEATS)
    args = ap.parse_args(argv)
    row = run(budget=args.budget, planner=args.planner, repeats=args.repeats)
    print(json.dumps(row, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
