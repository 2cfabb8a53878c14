"""The ``gwogm`` command line: thin glue over scenarios, gwsim, ogm and eval.

Each command group lives in its own module with a ``register(subparsers)`` function;
heavy imports happen inside the command handlers. Exit codes (docs/design.md): 0 success,
1 a ``--baseline`` check failed (and nothing else), 2 bad input (one line on stderr),
3 an internal error (one line), 130 interrupted.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence

from gwcore.errors import InputError

__all__ = [
    "main",
    "EXIT_OK",
    "EXIT_REGRESSION",
    "EXIT_BAD_INPUT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
]

EXIT_OK = 0
EXIT_REGRESSION = 1
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 3
EXIT_INTERRUPTED = 130

_GROUPS = (
    "gwogm.scenario_cmds",
    "gwogm.simulate_cmds",
    "gwogm.map_cmds",
    "gwogm.score_cmds",
    "gwogm.run_cmds",
    "gwogm.validate_cmds",
)


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as one line and exit 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"gwogm: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    import importlib

    parser = _Parser(prog="gwogm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in _GROUPS:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name == name:  # command group not built yet
                continue
            raise
        mod.register(sub)
    return parser


def _format_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    line: str | None = None,
) -> str:
    return f"gwogm: warning: {message}\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``gwogm``; returns the exit code."""
    warnings.formatwarning = _format_warning
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as e:
        sys.stderr.write(f"gwogm: error: {e}\n")
        return EXIT_BAD_INPUT
    except FileNotFoundError as e:
        sys.stderr.write(f"gwogm: error: {e.filename}: no such file\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write("gwogm: interrupted\n")
        return EXIT_INTERRUPTED
    except Exception as e:  # a bug, not bad input: never exit 1, the regression code
        sys.stderr.write(f"gwogm: internal error: {type(e).__name__}: {e}\n")
        return EXIT_INTERNAL


if __name__ == "__main__":
    raise SystemExit(main())
