"""``gwogm suite generate|run|score``: the benchmark suite (docs/suite.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from gwcore.outputs import OutputSet

from . import options
from .simulate_cmds import check_scheduler

__all__ = ["register"]


def _workers(args: argparse.Namespace) -> int:
    return int(args.workers or 1)


def _generate(args: argparse.Namespace) -> int:
    from eval.suite import generate_suite, load_suite

    suite = load_suite(args.suite)  # bad name or split: exit 2 before any output
    if args.split not in suite.splits:
        from eval.errors import EvalInputError

        raise EvalInputError(f"suite {suite.id} has no split {args.split!r}")
    # the library writes the folder plate by plate (resumable), so it is checked, not staged
    OutputSet().reserve(args.output, "-o", folder=True)
    if args.executor == "dask":
        check_scheduler(args.scheduler)
    n = len(suite.splits[args.split])
    index = generate_suite(
        args.suite,
        args.split,
        args.output,
        workers=options.clamp_workers(_workers(args), n) or 1,
        executor=args.executor,
        scheduler=args.scheduler,
        progress=not args.quiet,
    )
    print(f"wrote {index}")
    return 0


def _suite_folder(args: argparse.Namespace) -> Path:
    """The suite folder of ``run``: the argument when it holds an index, else a suite
    name whose ``--split`` is generated (resumably) into ``--data``."""
    from eval.errors import EvalInputError
    from eval.suite import INDEX_NAME, generate_suite, load_suite

    p = Path(args.suite)
    if (p / INDEX_NAME).is_file():
        return p
    suite = load_suite(args.suite)
    if args.split is None:
        raise EvalInputError(f"{args.suite}: a suite name needs --split (or give a suite folder)")
    folder = Path(args.data or f"{suite.id}-{args.split}")
    OutputSet().reserve(folder, "--data", folder=True)
    generate_suite(args.suite, args.split, folder, workers=_workers(args),
                   progress=not args.quiet)  # fmt: skip
    return folder


def _leaderboard(results: list, out: Path, title: str, baseline: str | None) -> int:
    """Write the table; with ``baseline``, exit 1 when the one mapper regressed past it."""
    import sys

    from eval.baseline import check, format_regressions, read_baseline
    from eval.suite import suite_scores, summarise, write_leaderboard

    base = (
        read_baseline(options.input_file(baseline, "--baseline", "baseline")) if baseline else None
    )
    files = write_leaderboard(results, out, title=title)
    print(files["md"].read_text(encoding="utf-8"), end="")
    print(f"wrote {', '.join(str(f) for f in files.values())}")
    if base is None:
        return 0
    regressions = check(suite_scores(summarise(results[0]), title), base)
    if regressions:
        sys.stderr.write(format_regressions(regressions) + "\n")
        sys.stderr.write(f"gwogm: {len(regressions)} metric(s) regressed against {baseline}\n")
        return 1
    print(f"baseline {baseline}: no regression ({len(base['metrics'])} metrics)")
    return 0


def _one_mapper_for_baseline(args: argparse.Namespace, n: int) -> None:
    if args.baseline and n != 1:
        from eval.errors import EvalInputError

        raise EvalInputError("--baseline checks one mapper; give --mapper once")


def _title(folder: Path) -> str:
    from eval.suite import complete_index

    idx = complete_index(folder)
    return f"{idx['suite']} / {idx['split']} ({len(idx['plates'])} plates)"


def _run(args: argparse.Namespace) -> int:
    from eval.suite import resolve_mapper, run_mapper, score_suite

    specs = [(s, resolve_mapper(s)[0]) for s in args.mapper]  # bad specs: exit 2 first
    _one_mapper_for_baseline(args, len(specs))
    folder = _suite_folder(args)
    out = Path(args.output or folder)
    OutputSet().reserve(out, "-o", folder=True)
    results = []
    for spec, name in specs:
        maps = Path(args.maps_root or folder / "maps") / name
        status = run_mapper(folder, spec, maps, workers=_workers(args), progress=not args.quiet)
        results.append(score_suite(folder, maps, mapper=name, errors=status))
    return _leaderboard(results, out, _title(folder), args.baseline)


def _score(args: argparse.Namespace) -> int:
    from eval.suite import complete_index, score_suite

    folder = Path(args.suite)
    complete_index(folder)
    maps = Path(args.maps)
    if not maps.is_dir():
        from eval.errors import EvalInputError

        raise EvalInputError(f"--maps {args.maps}: no such folder")
    out = Path(args.output or folder)
    OutputSet().reserve(out, "-o", folder=True)
    result = score_suite(folder, maps, mapper=args.name or maps.name)
    return _leaderboard([result], out, _title(folder), args.baseline)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("suite", help="the benchmark suite: generate, run a mapper, score")
    ps = p.add_subparsers(dest="suite_command", metavar="ACTION")
    ps.required = True

    g = ps.add_parser("generate", help="simulate one dataset per plate of a split + index.json")
    g.add_argument("suite", metavar="SUITE", help="shipped suite id (gwogm-suite-v1) or manifest")
    g.add_argument("--split", required=True, help="smoke, dev or test")
    g.add_argument("-o", "--output", required=True, metavar="DIR")
    g.add_argument(
        "--workers",
        type=options.workers,
        default=1,
        help="plates simulated at once (default 1; the files do not depend on it)",
    )
    g.add_argument("--quiet", action="store_true", help="no progress bar")
    options.add_executor_options(g)
    g.set_defaults(func=_generate)

    r = ps.add_parser("run", help="map every plate with a mapper, score, write the leaderboard")
    r.add_argument("suite", metavar="DIR|SUITE", help="a suite folder, or a suite id with --split")
    r.add_argument("--mapper", action="append", required=True, metavar="SPEC",
                   help="cone, wall, python:module:function or 'cmd:COMMAND {dataset} {map}' "
                   "(repeatable)")  # fmt: skip
    r.add_argument("--split", default=None, help="with a suite id: the split to generate")
    r.add_argument("--data", default=None, metavar="DIR",
                   help="with a suite id: its folder (default SUITE-SPLIT)")  # fmt: skip
    r.add_argument("--maps-root", default=None, metavar="DIR",
                   help="maps go to DIR/<mapper>/ (default the suite folder's maps/)")  # fmt: skip
    r.add_argument("-o", "--output", default=None, metavar="DIR",
                   help="leaderboard folder (default the suite folder)")  # fmt: skip
    r.add_argument("--workers", type=options.workers, default=1, help="plates mapped at once")
    r.add_argument("--baseline", default=None, metavar="BASE.json",
                   help="exit 1 when the mapper's medians regressed past it "
                   "(gwogm baseline write DIR/scores-MAPPER.json)")  # fmt: skip
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_run)

    s = ps.add_parser("score", help="score the map files of a folder against a suite")
    s.add_argument("suite", metavar="DIR", help="a suite folder (gwogm suite generate)")
    s.add_argument("--maps", required=True, metavar="MAPDIR", help="<plate id>.h5 map files")
    s.add_argument("--name", default=None, help="mapper name in the table (default MAPDIR's)")
    s.add_argument("-o", "--output", default=None, metavar="DIR",
                   help="leaderboard folder (default the suite folder)")  # fmt: skip
    s.add_argument("--baseline", default=None, metavar="BASE.json",
                   help="exit 1 when the mapper's medians regressed past it "
                   "(gwogm baseline write DIR/scores-MAPPER.json)")  # fmt: skip
    s.set_defaults(func=_score)
