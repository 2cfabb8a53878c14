"""``gwogm run`` and ``gwogm study``."""

from __future__ import annotations

import argparse

from .scenario_cmds import add_set_option, overrides_from

__all__ = ["register"]


def _workers(args: argparse.Namespace) -> int | None:
    from eval.errors import EvalInputError

    if args.workers is not None and args.workers < 1:
        raise EvalInputError(f"--workers must be at least 1 (got {args.workers})")
    return args.workers


def _run(args: argparse.Namespace) -> int:
    from eval.errors import EvalInputError
    from eval.run import run
    from eval.scores import headline

    if args.seed < 0:
        raise EvalInputError(f"--seed must be a non-negative integer (got {args.seed})")
    res = run(
        args.scenario,
        args.output,
        seed=args.seed,
        overrides=overrides_from(args),
        workers=_workers(args),
        progress=not args.quiet,
    )
    print(headline(res.scores))
    print(f"wrote {res.files['report']}")
    return 0


def _study(args: argparse.Namespace) -> int:
    from eval.study import axes_from_cli, study

    axes = axes_from_cli(
        arrangements=args.arrangements, snr_db=args.snr_db, step=args.step, vary=args.vary
    )
    res = study(
        args.scenario,
        args.output,
        axes=axes,
        seed=args.seed,
        overrides=overrides_from(args),
        workers=_workers(args),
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
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=None, help="simulation processes")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    add_set_option(p)
    p.set_defaults(func=_run)

    s = sub.add_parser("study", help="run a grid of scenarios and compare their scores")
    s.add_argument("scenario", metavar="SCENARIO")
    s.add_argument("-o", "--output", required=True, metavar="DIR")
    s.add_argument(
        "--arrangements", nargs="+", default=[], metavar="DEG,DEG",
        help='arrangement sets, e.g. "0,90" "0,45,90"',
    )  # fmt: skip
    s.add_argument("--snr-db", nargs="+", type=float, default=[], metavar="DB")
    s.add_argument("--step", nargs="+", type=float, default=[], metavar="M")
    s.add_argument(
        "--vary", action="append", default=[], metavar="KEY=[V1,V2]",
        help="any scenario key with a TOML array of values, e.g. mapping.threshold_db=[-26,-20]",
    )  # fmt: skip
    s.add_argument("--seed", type=int, default=0, help="base seed (per-point seeds derive)")
    s.add_argument("--workers", type=int, default=None, help="grid points run in parallel")
    s.add_argument(
        "--executor",
        choices=("process", "dask"),
        default="process",
        help="local process pool (default) or dask.distributed (extra [dask])",
    )
    s.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="dask scheduler address; without one a LocalCluster starts",
    )
    add_set_option(s)
    s.set_defaults(func=_study)
