"""The ``gwogm`` command line: thin glue over scenarios, gwsim, ogm and eval.

Each command group lives in its own module with a ``register(subparsers)`` function;
heavy imports happen inside the command handlers. Exit codes (docs/design.md): 0 success,
1 a ``--baseline`` check failed (and nothing else), 2 bad input (one line on stderr),
3 an internal error (one line), 130 interrupted, 141 standard output closed early;
nothing but a failed ``--baseline`` check exits 1.
"""

from __future__ import annotations

import _thread
import argparse
import io
import os
import signal
import sys
import threading
import warnings
from collections.abc import Sequence
from typing import Any

from gwcore.errors import InputError

__all__ = [
    "main",
    "EXIT_OK",
    "EXIT_REGRESSION",
    "EXIT_BAD_INPUT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_BROKEN_PIPE",
]

EXIT_OK = 0
EXIT_REGRESSION = 1
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 3
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141

_GROUPS = (
    "gwogm.scenario_cmds",
    "gwogm.simulate_cmds",
    "gwogm.map_cmds",
    "gwogm.slam_cmds",
    "gwogm.score_cmds",
    "gwogm.run_cmds",
    "gwogm.validate_cmds",
    "gwogm.suite_cmds",
    "gwogm.explore_cmds",
)


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as one line and exit 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"gwogm: error: {' '.join(message.split())}\n")
        raise SystemExit(EXIT_BAD_INPUT)


EPILOG = """exit codes:
  0    success
  1    a --baseline check found a regression (and nothing else)
  2    bad input: a wrong argument, file or value, an output that cannot be written
       or would overwrite an input, a run over the memory bound (one line on stderr)
  3    internal error: a bug in gwogm (one line on stderr; please report it)
  130  interrupted (Ctrl-C); nothing half-written is left: only resumable state
       (simulate --resume), or the whole outputs if they were being committed
  141  standard output closed early (e.g. gwogm scenarios | head -1); quiet
"""


def build_parser() -> argparse.ArgumentParser:
    import importlib

    parser = _Parser(
        prog="gwogm",
        description=__doc__.splitlines()[0],
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in _GROUPS:
        importlib.import_module(name).register(sub)
    return parser


def _format_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    line: str | None = None,
) -> str:
    return f"gwogm: warning: {message}\n"


class _Interrupts:
    """SIGINT while a command runs: one KeyboardInterrupt in the main process, remembered.

    Worker processes forked by a command inherit the handler and ignore the signal (a
    Ctrl-C reaches the whole process group; the main process stops them), so they print
    no traceback. The flag makes an interrupt count even when a library swallowed the
    KeyboardInterrupt or turned it into another error (numba's SystemError); one that
    landed in a callback that cannot raise is delivered again; worker threads' errors
    after an interrupt print nothing.
    """

    def __init__(self, *, program: bool = False) -> None:
        self.pid = os.getpid()
        self.seen = False
        self.program = program  # the whole process: leave SIGINT ignored on the way out
        self._previous: Any = None
        self._previous_alarm: Any = None
        self._previous_unraisable = sys.unraisablehook
        self._previous_thread_hook = threading.excepthook

    def _handler(self, signum: int, frame: Any) -> None:
        if os.getpid() != self.pid:
            return  # a forked worker: the main process handles the interrupt
        self.seen = True
        raise KeyboardInterrupt

    def _unraisable(self, u: Any) -> None:
        """The KeyboardInterrupt landed where Python cannot raise it (a weakref or
        ``__del__`` callback) and was dropped: say nothing, and interrupt again a moment
        later (SIGALRM in 10 ms), once this callback has returned."""
        if isinstance(u.exc_value, KeyboardInterrupt):
            if threading.current_thread() is threading.main_thread():
                old = signal.signal(signal.SIGALRM, self._handler)
                if self._previous_alarm is None:
                    self._previous_alarm = old
                signal.setitimer(signal.ITIMER_REAL, 0.01)
            else:  # from another thread the main one is interrupted when it next can be
                _thread.interrupt_main(signal.SIGINT)
            return
        self._previous_unraisable(u)

    def _thread_exception(self, a: Any) -> None:
        """After an interrupt, a worker thread's error is its consequence: no traceback."""
        if not self.seen:
            self._previous_thread_hook(a)

    def install(self) -> None:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handler)
        self._previous_unraisable = sys.unraisablehook
        self._previous_thread_hook = threading.excepthook
        sys.unraisablehook = self._unraisable
        threading.excepthook = self._thread_exception

    def uninstall(self) -> None:
        """Put the handlers back (run as the program, SIGINT stays ignored: nothing is
        left to interrupt, and a late or re-delivered one must not become a traceback).
        The pending re-delivery is cancelled first."""
        if self._previous_alarm is not None:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, self._previous_alarm)
            self._previous_alarm = None
        if self._previous is not None:
            signal.signal(signal.SIGINT, signal.SIG_IGN if self.program else self._previous)
            self._previous = None
        sys.unraisablehook = self._previous_unraisable
        threading.excepthook = self._previous_thread_hook


def _quiet_stdout() -> None:
    """Point stdout at /dev/null after a broken pipe, so that the flush at exit cannot
    raise again (Python docs, "Note on SIGPIPE")."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError, io.UnsupportedOperation):
        pass


def _exit_code_of(e: SystemExit) -> int:
    """argparse exits 0 (--help) or 2 (usage); any other SystemExit (a library calling
    sys.exit) must not pass for a regression."""
    code = e.code
    if code is None or code == 0:
        return EXIT_OK
    if code in (EXIT_BAD_INPUT, EXIT_INTERRUPTED):
        return int(code)
    sys.stderr.write(f"gwogm: internal error: exit({code!r}) called\n")
    return EXIT_INTERNAL


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split())


def _run(argv: Sequence[str] | None, interrupts: _Interrupts) -> int:
    try:
        args = build_parser().parse_args(argv)
        code = int(args.func(args) or 0)
        sys.stdout.flush()
        return code
    except SystemExit as e:
        return _exit_code_of(e)
    except KeyboardInterrupt:
        interrupts.seen = True
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_BROKEN_PIPE
    except InputError as e:
        if interrupts.seen:
            return EXIT_INTERRUPTED
        sys.stderr.write(f"gwogm: error: {_one_line(e)}\n")
        return EXIT_BAD_INPUT
    except FileNotFoundError as e:
        if interrupts.seen:
            return EXIT_INTERRUPTED
        sys.stderr.write(f"gwogm: error: {e.filename}: no such file\n")
        return EXIT_BAD_INPUT
    except Exception as e:  # a bug, not bad input: never exit 1, the regression code
        if interrupts.seen:  # e.g. numba's SystemError around a KeyboardInterrupt
            return EXIT_INTERRUPTED
        sys.stderr.write(f"gwogm: internal error: {type(e).__name__}: {_one_line(e)}\n")
        return EXIT_INTERNAL


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``gwogm``; returns the exit code (see :data:`EPILOG`)."""
    warnings.formatwarning = _format_warning
    interrupts = _Interrupts(program=argv is None)
    code = EXIT_INTERRUPTED
    try:
        interrupts.install()
        code = _run(argv, interrupts)
    except KeyboardInterrupt:  # a second Ctrl-C while the first was handled
        interrupts.seen = True
    finally:
        while True:  # an interrupt landing while the handlers are put back counts too
            try:
                interrupts.uninstall()
                break
            except KeyboardInterrupt:
                interrupts.seen = True
    if interrupts.seen:
        sys.stderr.write("gwogm: interrupted\n")
        return EXIT_INTERRUPTED
    return code


if __name__ == "__main__":
    raise SystemExit(main())
