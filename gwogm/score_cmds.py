"""``gwogm score`` and ``gwogm baseline write``."""

from __future__ import annotations

import argparse
import sys

__all__ = ["register"]


def _score(args: argparse.Namespace) -> int:
    from eval.baseline import check, format_regressions, read_baseline
    from eval.scores import headline, score_file, write_json

    baseline = read_baseline(args.baseline) if args.baseline else None
    scored = score_file(args.map, dataset=args.dataset)
    if args.json:
        write_json(scored.scores, args.json)
    if args.plots:
        from eval.plots import write_plots

        write_plots(scored, args.plots)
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
    from eval.scores import read_json

    tolerances = {}
    for t in args.tolerance:
        name, value, rel = parse_tolerance(t)
        tolerances[name] = (value, rel)
    scores = read_json(args.scores, what="scores")
    if not isinstance(scores, dict) or "range" not in scores or "map" not in scores:
        from eval.errors import EvalInputError

        raise EvalInputError(f"{args.scores}: not a gwogm scores file (no 'range'/'map')")
    p = write_baseline(scores, args.output, tolerances=tolerances)
    print(f"wrote {p}")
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
