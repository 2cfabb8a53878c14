"""Class 7 in process: an interrupt is exit 130 and one line, whatever a library does
with the KeyboardInterrupt (swallows it, wraps it as numba does, or has it land in a
callback that cannot raise). The child-process tests are in test_cli_concurrency.py."""

from __future__ import annotations

import gc
import signal

import pytest

from gwogm import cli
from gwogm.cli import main


def _command(body):
    def build():
        parser = real()
        sub = parser._subparsers._group_actions[0]  # type: ignore[union-attr]
        sub.choices["scenarios"].set_defaults(func=lambda args: body())
        return parser

    real = cli.build_parser
    return build


def _swallowed() -> int:
    try:
        signal.raise_signal(signal.SIGINT)
    except KeyboardInterrupt:
        pass  # a library that catches it and carries on
    return 0


def _wrapped() -> int:
    try:
        signal.raise_signal(signal.SIGINT)
    except KeyboardInterrupt as e:  # numba: "returned a result with an exception set"
        raise SystemError("<numba function> returned a result with an exception set") from e
    return 0


class _Interrupts:
    def __del__(self) -> None:
        signal.raise_signal(signal.SIGINT)  # lands where Python cannot raise


def _in_a_finaliser() -> int:
    x = _Interrupts()
    del x
    gc.collect()
    for _ in range(1000):  # the work goes on; the interrupt must still stop it
        sum(range(100))
    return 0


@pytest.mark.parametrize("body", [_swallowed, _wrapped, _in_a_finaliser])
def test_an_interrupt_is_130_and_one_line(monkeypatch, capsys, body):
    monkeypatch.setattr(cli, "build_parser", _command(body))
    assert main(["scenarios"]) == 130
    assert capsys.readouterr().err == "gwogm: interrupted\n"


def test_the_handler_is_restored(monkeypatch, capsys):
    before = signal.getsignal(signal.SIGINT)
    monkeypatch.setattr(cli, "build_parser", _command(lambda: 0))
    assert main(["scenarios"]) == 0
    assert signal.getsignal(signal.SIGINT) is before
