"""Class 2: a crash never reads as a regression; a baseline always gates something.

Exit 1 means a ``--baseline`` check failed and nothing else: bad input exits 2, a bug 3
(one line), an interrupt 130, a closed stdout 141 (quietly).
"""

from __future__ import annotations

import json
import math

import pytest
from cli_helpers import gwogm, one_error_line, snapshot

from gwogm import cli
from gwogm.cli import main


def _broken_command(exc: BaseException):
    def build():
        parser = real()
        sub = parser._subparsers._group_actions[0]  # type: ignore[union-attr]
        sub.choices["scenarios"].set_defaults(func=lambda args: (_ for _ in ()).throw(exc))
        return parser

    real = cli.build_parser
    return build


@pytest.mark.parametrize(
    "exc",
    [RuntimeError("boom\nsecond line"), SystemExit(1), SystemExit("bye"), MemoryError()],
)
def test_a_crash_is_exit_3_in_one_line(monkeypatch, capsys, exc):
    monkeypatch.setattr(cli, "build_parser", _broken_command(exc))
    assert main(["scenarios"]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("gwogm: internal error:"), err


def test_usage_errors_are_exit_2_and_help_is_0(capsys):
    assert main(["no-such-command"]) == 2
    one_error_line(capsys.readouterr().err)
    assert main([]) == 2
    one_error_line(capsys.readouterr().err)
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "exit codes:" in out and "130" in out and "141" in out


def test_closed_stdout_is_quiet():
    """``gwogm scenarios | true``: the reader is gone before gwogm writes."""
    p = gwogm("scenarios")
    assert p.stdout is not None
    p.stdout.close()
    _, err = p.communicate(timeout=120)
    assert p.returncode == 141, err
    assert err == ""


def _baseline(value):
    return {
        "format": "gwogm.baseline",
        "format_version": 1,
        "source": {},
        "metrics": {"map.f1": {"value": value, "better": "higher", "rel": 0.0, "abs": 0.02}},
    }


@pytest.mark.parametrize("value", [math.nan, math.inf, "0.9", [0.9], None, True])
def test_a_baseline_that_checks_nothing_is_refused(work, capsys, value):
    base = work / "b.json"
    base.write_text(json.dumps(_baseline(value)))
    before = snapshot(work)
    assert main(["score", str(work / "m.h5"), "--baseline", str(base)]) == 2
    one_error_line(capsys.readouterr().err, "map.f1", "value")
    assert snapshot(work) == before


def test_an_empty_baseline_is_refused(work, capsys):
    doc = _baseline(0.9)
    doc["metrics"] = {}
    (work / "b.json").write_text(json.dumps(doc))
    assert main(["score", str(work / "m.h5"), "--baseline", str(work / "b.json")]) == 2
    one_error_line(capsys.readouterr().err, "no metric")


def test_baseline_write_from_scores_without_metrics_is_refused(tmp_path, capsys):
    scores = tmp_path / "s.json"
    scores.write_text(json.dumps({"range": {"sigma_mm": None}, "map": {}}))
    before = snapshot(tmp_path)
    assert main(["baseline", "write", str(scores), "-o", str(tmp_path / "b.json")]) == 2
    one_error_line(capsys.readouterr().err, str(scores), "none of the gated metrics")
    assert snapshot(tmp_path) == before
