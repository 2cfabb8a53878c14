"""``gwogm simulate``, ``gwogm plot ascan|bscan`` and ``gwogm sweep``."""

from __future__ import annotations

import argparse
import os

from gwcore.outputs import OutputSet

from . import options
from .scenario_cmds import add_set_option, overrides_from, scenario_inputs

__all__ = ["register", "check_scheduler", "add_max_memory_option"]

#: Seconds to wait for a dask scheduler to accept a connection before giving up.
SCHEDULER_TIMEOUT = 3.0


def add_max_memory_option(p: argparse.ArgumentParser) -> None:
    """The ``--max-memory`` option of the commands whose memory is estimated."""
    p.add_argument(
        "--max-memory",
        type=options.memory_size,
        default=None,
        metavar="SIZE",
        help="refuse a run estimated to need more memory, e.g. 16G "
        "(default 8 GiB or half the physical memory, whichever is less)",
    )


def check_scheduler(address: str | None) -> None:
    """Fail fast, before any output is opened, when a dask scheduler does not answer."""
    import socket
    from urllib.parse import urlsplit

    from gwcore.errors import InputError

    if address is None:
        return
    url = urlsplit(address if "://" in address else f"tcp://{address}")
    if url.scheme not in ("tcp", "tls"):
        return  # inproc://, ucx://: nothing to probe with a socket
    try:
        host, port = url.hostname, url.port or 8786
    except ValueError as e:
        raise InputError(f"--scheduler {address!r}: not an address ({e})") from None
    try:
        with socket.create_connection((host or "localhost", port), timeout=SCHEDULER_TIMEOUT):
            pass
    except OSError as e:
        reason = e.strerror or type(e).__name__
        raise InputError(
            f"--scheduler {address!r}: no dask scheduler answers there ({reason})"
        ) from None


def _simulate(args: argparse.Namespace) -> int:
    import scenarios
    from gwcore.resources import check_memory
    from gwsim import simulate_dataset
    from gwsim.budget import simulate_memory
    from gwsim.dataset import part_path

    inputs = scenario_inputs(args.scenario)
    out = OutputSet(inputs=inputs)
    target = out.reserve(args.output, "-o")
    out.reserve(part_path(target), "-o (its .part)")
    s = scenarios.load(args.scenario, overrides_from(args))
    n_poses = len(scenarios.robot_poses(s.robot))
    workers = options.clamp_workers(args.workers, n_poses)
    n = workers or os.cpu_count() or 1
    check_memory(simulate_memory(s, workers=min(n, n_poses)), args.max_memory, f"simulating {s.id}")
    if args.executor == "dask":
        check_scheduler(args.scheduler)
    path = simulate_dataset(
        s,
        target,
        seed=args.seed,
        workers=workers,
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

    dataset = options.input_file(args.dataset, what="dataset")
    with OutputSet(inputs=[dataset]) as out:
        staged = out.file(args.output, "-o")
        plot_ascan(dataset, staged, pose=args.pose, arrangement=args.arrangement)
    print(f"wrote {args.output}")
    return 0


def _plot_bscan(args: argparse.Namespace) -> int:
    from eval.plots import plot_bscan

    dataset = options.input_file(args.dataset, what="dataset")
    with OutputSet(inputs=[dataset]) as out:
        staged = out.file(args.output, "-o")
        plot_bscan(dataset, staged, arrangement=args.arrangement, receiver=args.receiver)
    print(f"wrote {args.output}")
    return 0


def frequency_range(text: str) -> object:
    """``--frequencies``: ``START:STOP:STEP`` or ``F1,F2,...`` Hz, at most
    :data:`options.MAX_SWEEP_FREQUENCIES` of them (counted before any array is made)."""
    from gwsim.sweep import parse_range

    limit = options.MAX_SWEEP_FREQUENCIES
    if "," in text or ":" not in text:
        count = len([v for v in text.split(",") if v.strip()])
    else:
        try:
            start, stop, step = (float(v) for v in text.split(":"))
            count = int((stop - start) / step) + 1 if step > 0 and stop >= start else 0
        except (ValueError, OverflowError, ZeroDivisionError):
            count = 0  # parse_range says what is wrong
    if count > limit:
        raise argparse.ArgumentTypeError(f"{text}: {count} frequencies; at most {limit}")
    try:
        return parse_range(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _sweep(args: argparse.Namespace) -> int:
    import scenarios
    from gwsim.plots import plot_sweep
    from gwsim.sweep import frequency_sweep

    with OutputSet(inputs=scenario_inputs(args.scenario)) as out:
        staged = out.file(args.output, "-o")
        s = scenarios.load(args.scenario, overrides_from(args))
        result = frequency_sweep(s, args.frequencies, seed=args.seed, progress=not args.quiet)
        plot_sweep(result, staged)
    print(f"wrote {args.output}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="simulate a scenario into a dataset file (HDF5)")
    p.add_argument("scenario", metavar="SCENARIO", help="built-in id or TOML file")
    p.add_argument("-o", "--output", required=True, metavar="DATA.h5")
    p.add_argument("--seed", type=options.seed, default=0, help="base seed (default 0)")
    p.add_argument(
        "--workers",
        type=options.workers,
        default=None,
        help=f"processes, 1..{options.MAX_WORKERS} (default: all cores; at most one per pose)",
    )
    p.add_argument("--resume", action="store_true", help="continue an interrupted run")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    options.add_executor_options(p)
    add_max_memory_option(p)
    add_set_option(p)
    p.set_defaults(func=_simulate)

    pl = sub.add_parser("plot", help="plot A-scans or a B-scan of a dataset")
    pls = pl.add_subparsers(dest="plot_command", metavar="KIND")
    pls.required = True
    index = options.bounded_int(0, 2**31 - 1)
    a = pls.add_parser("ascan", help="raw, filtered and envelope of one pose, true arrivals marked")
    a.add_argument("dataset", metavar="DATA.h5")
    a.add_argument("--pose", type=index, default=0)
    a.add_argument("--arrangement", type=index, default=0, help="arrangement index")
    a.add_argument("-o", "--output", required=True, metavar="A.png", type=options.image_output)
    a.set_defaults(func=_plot_ascan)
    b = pls.add_parser("bscan", help="envelopes of every pose as an image")
    b.add_argument("dataset", metavar="DATA.h5")
    b.add_argument("--arrangement", type=index, default=0, help="arrangement index")
    b.add_argument("--receiver", type=index, default=0, help="receiver index")
    b.add_argument("-o", "--output", required=True, metavar="B.png", type=options.image_output)
    b.set_defaults(func=_plot_bscan)

    sw = sub.add_parser("sweep", help="stack A-scans against excitation frequency (paper Fig. 12b)")
    sw.add_argument("scenario", metavar="SCENARIO")
    sw.add_argument(
        "--frequencies",
        type=frequency_range,
        default="100e3:250e3:5e3",
        metavar="START:STOP:STEP",
        help=f"Hz, inclusive (default 100e3:250e3:5e3; at most "
        f"{options.MAX_SWEEP_FREQUENCIES} frequencies)",
    )
    sw.add_argument("--seed", type=options.seed, default=0)
    sw.add_argument("--quiet", action="store_true")
    sw.add_argument("-o", "--output", required=True, metavar="SWEEP.png", type=options.image_output)
    add_set_option(sw)
    sw.set_defaults(func=_sweep)
