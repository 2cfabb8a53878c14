"""``gwogm run`` and ``gwogm study``."""

from __future__ import annotations

import argparse

from gwcore.outputs import OutputSet

from . import options
from .scenario_cmds import add_set_option, overrides_from, scenario_inputs
from .simulate_cmds import add_max_memory_option, check_scheduler

__all__ = ["register"]


def _run(args: argparse.Namespace) -> int:
    import os

    import scenarios
    from eval.run import run
    from eval.scores import headline
    from gwcore.resources import check_memory
    from gwsim.budget import simulate_memory

    # the run's library writes its folder as it goes (the map records the dataset's path
    # in it), so the folder is checked, not staged
    OutputSet(inputs=scenario_inputs(args.scenario)).reserve(args.output, "-o", folder=True)
    overrides = overrides_from(args)
    s = scenarios.load(args.scenario, overrides)
    n_poses = len(scenarios.robot_poses(s.robot))
    workers = options.clamp_workers(args.workers, n_poses)
    n = min(workers or os.cpu_count() or 1, n_poses)
    check_memory(simulate_memory(s, workers=n), args.max_memory, f"simulating {s.id}")
    res = run(
        args.scenario,
        args.output,
        seed=args.seed,
        overrides=overrides,
        workers=workers,
        progress=not args.quiet,
        model=args.model,
    )
    print(headline(res.scores))
    print(f"wrote {res.files['report']}")
    return 0


def _study(args: argparse.Namespace) -> int:
    from eval.study import axes_from_cli, grid_points, study

    OutputSet(inputs=scenario_inputs(args.scenario)).reserve(args.output, "-o", folder=True)
    axes = axes_from_cli(
        arrangements=args.arrangements, snr_db=args.snr_db, step=args.step, vary=args.vary
    )
    workers = options.clamp_workers(args.workers, len(grid_points(axes)))
    if args.executor == "dask":
        check_scheduler(args.scheduler)
    res = study(
        args.scenario,
        args.output,
        axes=axes,
        seed=args.seed,
        overrides=overrides_from(args),
        workers=workers,
        executor=args.executor,
        scheduler=args.scheduler,
    )
    print(res.table_text())
    print(f"wrote {res.files['csv']}, {res.files['json']}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="simulate + map + score + plots + report into a folder")
    p.add_argument("scenario", metavar="SCENARIO")
    p.add_argument("-o", "--output", required=True, metavar="DIR")
    p.add_argument("--seed", type=options.seed, default=0)
    p.add_argument(
        "--workers",
        type=options.workers,
        default=None,
        help=f"simulation processes, 1..{options.MAX_WORKERS} (at most one per pose)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    options.add_model_option(p)
    add_max_memory_option(p)
    add_set_option(p)
    p.set_defaults(func=_run)

    s = sub.add_parser("study", help="run a grid of scenarios and compare their scores")
    s.add_argument("scenario", metavar="SCENARIO")
    s.add_argument("-o", "--output", required=True, metavar="DIR")
    s.add_argument(
        "--arrangements", nargs="+", default=[], metavar="DEG,DEG",
        help='arrangement sets, e.g. "0,90" "0,45,90"',
    )  # fmt: skip
    s.add_argument("--snr-db", nargs="+", type=options.finite_float, default=[], metavar="DB")
    s.add_argument("--step", nargs="+", type=options.positive_float, default=[], metavar="M")
    s.add_argument(
        "--vary", action="append", default=[], metavar="KEY=[V1,V2]",
        help="any scenario key with a TOML array of values, e.g. mapping.threshold_db=[-26,-20]",
    )  # fmt: skip
    s.add_argument(
        "--seed", type=options.seed, default=0, help="base seed (per-point seeds derive)"
    )
    s.add_argument(
        "--workers",
        type=options.workers,
        default=None,
        help=f"grid points run in parallel, 1..{options.MAX_WORKERS} (at most one per point)",
    )
    options.add_executor_options(s)
    add_set_option(s)
    s.set_defaults(func=_study)
