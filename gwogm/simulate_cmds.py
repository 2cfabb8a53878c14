"""``gwogm simulate``, ``gwogm plot ascan|bscan`` and ``gwogm sweep``."""

from __future__ import annotations

import argparse

from .scenario_cmds import add_set_option, overrides_from

__all__ = ["register"]


def _simulate(args: argparse.Namespace) -> int:
    import scenarios
    from gwsim import simulate_dataset

    s = scenarios.load(args.scenario, overrides_from(args))
    path = simulate_dataset(
        s,
        args.output,
        seed=args.seed,
        workers=args.workers,
        resume=args.resume,
        progress=not args.quiet,
        executor=args.executor,
        scheduler=args.scheduler,
    )
    if not args.quiet:
        print(f"wrote {path}")
    return 0


def _plot_ascan(args: argparse.Namespace) -> int:
    from eval.plots import plot_ascan

    plot_ascan(args.dataset, args.output, pose=args.pose, arrangement=args.arrangement)
    print(f"wrote {args.output}")
    return 0


def _plot_bscan(args: argparse.Namespace) -> int:
    from eval.plots import plot_bscan

    plot_bscan(args.dataset, args.output, arrangement=args.arrangement, receiver=args.receiver)
    print(f"wrote {args.output}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    import scenarios
    from eval.errors import EvalInputError
    from gwsim.plots import plot_sweep
    from gwsim.sweep import frequency_sweep, parse_range

    s = scenarios.load(args.scenario, overrides_from(args))
    try:
        freqs = parse_range(args.frequencies)
    except ValueError as e:
        raise EvalInputError(f"--frequencies: {e}") from None
    result = frequency_sweep(s, freqs, seed=args.seed, progress=not args.quiet)
    plot_sweep(result, args.output)
    print(f"wrote {args.output}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="simulate a scenario into a dataset file (HDF5)")
    p.add_argument("scenario", metavar="SCENARIO", help="built-in id or TOML file")
    p.add_argument("-o", "--output", required=True, metavar="DATA.h5")
    p.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted run")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--executor",
        choices=("process", "dask"),
        default="process",
        help="local process pool (default) or dask.distributed (extra [dask])",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="dask scheduler address; without one a LocalCluster starts",
    )
    add_set_option(p)
    p.set_defaults(func=_simulate)

    pl = sub.add_parser("plot", help="plot A-scans or a B-scan of a dataset")
    pls = pl.add_subparsers(dest="plot_command", metavar="KIND")
    pls.required = True
    a = pls.add_parser("ascan", help="raw, filtered and envelope of one pose, true arrivals marked")
    a.add_argument("dataset", metavar="DATA.h5")
    a.add_argument("--pose", type=int, default=0)
    a.add_argument("--arrangement", type=int, default=0, help="arrangement index")
    a.add_argument("-o", "--output", required=True, metavar="A.png")
    a.set_defaults(func=_plot_ascan)
    b = pls.add_parser("bscan", help="envelopes of every pose as an image")
    b.add_argument("dataset", metavar="DATA.h5")
    b.add_argument("--arrangement", type=int, default=0, help="arrangement index")
    b.add_argument("--receiver", type=int, default=0, help="receiver index")
    b.add_argument("-o", "--output", required=True, metavar="B.png")
    b.set_defaults(func=_plot_bscan)

    sw = sub.add_parser("sweep", help="stack A-scans against excitation frequency (paper Fig. 12b)")
    sw.add_argument("scenario", metavar="SCENARIO")
    sw.add_argument(
        "--frequencies",
        default="100e3:250e3:5e3",
        metavar="START:STOP:STEP",
        help="Hz, inclusive (default 100e3:250e3:5e3)",
    )
    sw.add_argument("--seed", type=int, default=0)
    sw.add_argument("--quiet", action="store_true")
    sw.add_argument("-o", "--output", required=True, metavar="SWEEP.png")
    add_set_option(sw)
    sw.set_defaults(func=_sweep)
