"""``gwogm score`` and ``gwogm baseline write``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gwcore.outputs import OutputSet

from . import options

__all__ = ["register"]


def _recorded_dataset(map_path: Path) -> list[Path]:
    """The dataset a map records (an input of ``score`` that no output may overwrite);
    nothing when the map cannot tell (:func:`eval.scores.score_file` then says why)."""
    try:
        import h5py

        with h5py.File(map_path, "r") as f:
            src = f.attrs.get("source_dataset")
    except (OSError, ValueError):
        return []
    if isinstance(src, bytes):
        src = src.decode("utf-8", "replace")
    return [Path(src)] if isinstance(src, str) and src else []


def _score(args: argparse.Namespace) -> int:
    from eval.baseline import check, format_regressions, read_baseline
    from eval.scores import headline, score_file, write_json

    map_path = options.input_file(args.map, what="map")
    inputs = [map_path]
    if args.dataset is not None:
        inputs.append(options.input_file(args.dataset, "--dataset", "dataset"))
    else:
        inputs += _recorded_dataset(map_path)
    if args.baseline:
        inputs.append(options.input_file(args.baseline, "--baseline", "baseline"))
    with OutputSet(inputs=inputs) as out:
        staged_json = None if args.json is None else out.file(args.json, "--json")
        staged_plots = None if args.plots is None else out.folder(args.plots, "--plots")
        baseline = read_baseline(args.baseline) if args.baseline else None
        scored = score_file(map_path, dataset=args.dataset)
        if staged_json is not None:
            write_json(scored.scores, staged_json)
        if staged_plots is not None:
            from eval.plots import write_plots

            write_plots(scored, staged_plots)
    print(headline(scored.scores))
    if baseline is not None:
        regressions = check(scored.scores, baseline)
        if regressions:
            sys.stderr.write(format_regressions(regressions) + "\n")
            sys.stderr.write(
                f"gwogm: {len(regressions)} metric(s) regressed against {args.baseline}\n"
            )
            return 1
        print(f"baseline {args.baseline}: no regression ({len(baseline['metrics'])} metrics)")
    return 0


def _baseline_write(args: argparse.Namespace) -> int:
    from eval.baseline import parse_tolerance, write_baseline
    from eval.errors import BaselineFormatError, EvalInputError
    from eval.scores import read_json

    tolerances = {}
    for t in args.tolerance:
        try:
            name, value, rel = parse_tolerance(t)
        except EvalInputError as e:
            raise type(e)(f"--tolerance {e}") from None  # the library names no flag
        tolerances[name] = (value, rel)
    scores_path = options.input_file(args.scores, what="scores")
    with OutputSet(inputs=[scores_path]) as out:
        staged = out.file(args.output, "-o")
        scores = read_json(scores_path, what="scores")
        if not isinstance(scores, dict) or "range" not in scores or "map" not in scores:
            raise EvalInputError(f"{args.scores}: not a gwogm scores file (no 'range'/'map')")
        try:
            write_baseline(scores, staged, tolerances=tolerances)
        except BaselineFormatError as e:
            raise BaselineFormatError(f"{args.scores}: {e}") from None
    print(f"wrote {args.output}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("score", help="score a map against its dataset's truth")
    p.add_argument("map", metavar="MAP.h5")
    p.add_argument("--json", metavar="SCORES.json", help="write the scores JSON here")
    p.add_argument("--plots", metavar="DIR", help="write map, histogram and arrangement PNGs")
    p.add_argument("--baseline", metavar="BASE.json", help="exit 1 when a metric regressed past it")
    p.add_argument(
        "--dataset",
        metavar="DATA.h5",
        help="the map's dataset, if moved from its recorded path (sha256 still checked)",
    )
    p.set_defaults(func=_score)

    b = sub.add_parser("baseline", help="write a regression baseline from a scores file")
    bs = b.add_subparsers(dest="baseline_command", metavar="ACTION")
    bs.required = True
    w = bs.add_parser("write", help="write a baseline with per-metric tolerances")
    w.add_argument("scores", metavar="SCORES.json")
    w.add_argument("-o", "--output", required=True, metavar="BASE.json")
    w.add_argument(
        "--tolerance",
        action="append",
        default=[],
        metavar="METRIC=VALUE",
        help="allowance for one metric: 10%% (relative) or 0.2 (absolute, metric units)",
    )
    w.set_defaults(func=_baseline_write)
