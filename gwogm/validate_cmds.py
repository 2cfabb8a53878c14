"""``gwogm validate``: the ray model against the full-wave reference (issue 7)."""

from __future__ import annotations

import argparse

from gwcore.outputs import OutputSet

from . import options

__all__ = ["register"]


def _validate(args: argparse.Namespace) -> int:
    from eval.errors import EvalInputError
    from fullwave import case_names, run_validation

    if args.all == (args.case is not None):
        raise EvalInputError("give one CASE or --all (cases: " + ", ".join(case_names()) + ")")
    if args.case is not None and args.case not in case_names():
        raise EvalInputError(
            f"unknown validation case {args.case!r}; known: {', '.join(case_names())}"
        )
    names = case_names() if args.all else [args.case]
    # the harness writes its folder case by case: checked, not staged
    OutputSet().reserve(args.output, "-o", folder=True)
    doc = run_validation(
        names,
        args.output,
        spacing=args.spacing * 1e-3,
        plots=not args.no_plots,
        progress=not args.quiet,
    )
    if not args.quiet:
        print(f"wrote {args.output}/validation.json ({doc['wall_s']} s)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "validate",
        help="ray model vs full-wave (devito) A-scans on canonical cases (slow)",
        description="Ray and full-wave A-scans of the canonical cases of issue 7; writes "
        "DIR/validation.json, one overlay plot and one .npz of traces per case.",
    )
    p.add_argument("case", nargs="?", metavar="CASE", help="one case (see --list)")
    p.add_argument("--all", action="store_true", help="every case")
    p.add_argument("-o", "--output", required=True, metavar="DIR")
    p.add_argument(
        "--spacing",
        type=options.positive_float,
        default=1.0,
        metavar="MM",
        help="full-wave grid spacing, mm",
    )
    p.add_argument("--no-plots", action="store_true", help="JSON only")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_validate)
