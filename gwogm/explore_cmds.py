"""``gwogm explore``: frontier exploration of a simulated plate (docs/exploration.md)."""

from __future__ import annotations

import argparse

from gwcore.outputs import OutputSet

from . import options
from .scenario_cmds import add_set_option, overrides_from, scenario_inputs

__all__ = ["register", "PLANNERS"]

#: ``explore.planner.PLANNERS``, written out so that building the parser does not import
#: the planner (numba, scipy); tests/explore/test_explore_cli.py checks they agree.
PLANNERS = ("frontier", "random-frontier", "gain")


def _explore(args: argparse.Namespace) -> int:
    import sys

    import scenarios
    from eval.scores import headline, score_file, write_json
    from explore import ExploreParams, SessionParams, explore, write_run

    OutputSet(inputs=scenario_inputs(args.scenario)).reserve(args.output, "-o", folder=True)
    s = scenarios.load(args.scenario, overrides_from(args))
    session = SessionParams(
        reach=args.reach,
        extent=args.extent,
        plan_resolution=args.plan_resolution,
        clearance=args.clearance,
        model=args.model,
        blind_range=args.blind_range,
    )
    params = ExploreParams(
        planner=args.planner, budget=args.budget, step=args.step, min_gain=args.min_gain,
        session=session, standoff=args.standoff, wall_ends=not args.no_wall_ends,
    )  # fmt: skip

    def progress(n: int, coverage: float) -> None:
        if not args.quiet:
            sys.stderr.write(f"\rpose {n}: live coverage {coverage:.3f}")
            sys.stderr.flush()

    run = explore(s, seed=args.seed, params=params, progress=progress)
    if not args.quiet:
        sys.stderr.write("\n")
    files = write_run(run, args.output)
    scored = score_file(files["map"])
    write_json(scored.scores, files["map"].parent / "scores.json")
    sm = run.summary()
    print(
        f"{sm['poses']} poses, path {sm['path_length_m']:.2f} m, stop: {sm['stop']}"
        + (f" at true pose ({sm['crash_pose'][0]:.3f}, {sm['crash_pose'][1]:.3f}) m"
           if sm["crashed"] else "")
    )  # fmt: skip
    left = [f for f in sm["unexplored_frontiers"] if not f["reachable"]]
    if left:
        print(f"unexplored frontier: {len(left)} cluster(s) not reachable, e.g. "
              f"({left[0]['x']:.3f}, {left[0]['y']:.3f}) m")  # fmt: skip
    print(headline(scored.scores))
    print(f"wrote {args.output}/ (data.h5, map.h5, map.png, path.csv, frames.png, "
          "explore.json, scores.json)")  # fmt: skip
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "explore", help="explore a simulated plate with a frontier planner (sense on demand)"
    )
    p.add_argument("scenario", metavar="SCENARIO")
    p.add_argument("-o", "--output", required=True, metavar="DIR")
    p.add_argument(
        "--planner",
        choices=PLANNERS,
        default="frontier",
        help="frontier (nearest), random-frontier (baseline) or gain (per metre)",
    )
    p.add_argument(
        "--budget",
        type=options.bounded_int(1, 100_000),
        default=400,
        metavar="N",
        help="most poses measured (default 400)",
    )
    p.add_argument("--seed", type=options.seed, default=0)
    p.add_argument(
        "--step",
        type=options.positive_float,
        default=None,
        metavar="M",
        help="m between measurements (default the scenario's robot.step)",
    )
    p.add_argument(
        "--min-gain",
        type=options.positive_float,
        default=0.004,
        metavar="M2",
        help="unknown area (m^2) a move must promise (default 0.004)",
    )
    p.add_argument(
        "--reach",
        type=options.positive_float,
        default=2.0,
        metavar="M",
        help="half-side of the map grid about the start position (default 2 m)",
    )
    p.add_argument(
        "--extent",
        type=options.extent,
        default=None,
        metavar="X0,Y0,X1,Y1",
        help="explicit map extent in m instead of --reach",
    )
    p.add_argument(
        "--plan-resolution",
        type=options.positive_float,
        default=0.01,
        metavar="M",
        help="cell size of the planner's live map (default 0.01 m)",
    )
    p.add_argument(
        "--clearance",
        type=options.positive_float,
        default=None,
        metavar="M",
        help="footprint radius (default the farthest sensor + 1 cm)",
    )
    p.add_argument(
        "--blind-range",
        type=options.positive_float,
        default=0.15,
        metavar="M",
        help="range within which the sensor does not hear an edge (default 0.15 m)",
    )
    p.add_argument(
        "--standoff",
        type=options.positive_float,
        default=None,
        metavar="M",
        help="distance kept from every edge heard (default the blind range)",
    )
    p.add_argument(
        "--no-wall-ends",
        action="store_true",
        help="stop when no frontier is worth a move, without viewing the walls' open ends",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress line")
    options.add_model_option(p)
    add_set_option(p)
    p.set_defaults(func=_explore)
