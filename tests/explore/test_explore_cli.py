"""``gwogm explore`` refuses bad input with exit 2 and one line (docs/design.md, Errors
and exit codes), before any simulation."""

from __future__ import annotations

from pathlib import Path

import pytest

from gwogm.cli import main


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--budget", "0"], "--budget"),
        (["--planner", "nearest"], "--planner"),
        (["--extent", "1,0,0,1"], "--extent"),
        (["--clearance", "-0.1"], "--clearance"),
    ],
)
def test_bad_options_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], needle: str
) -> None:
    code = main(["explore", "paper-fea-plate-v1", "-o", str(tmp_path / "run"), *args])
    err = capsys.readouterr().err
    assert code == 2
    assert needle in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()


def test_unknown_scenario_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["explore", "no-such-plate-v1", "-o", str(tmp_path / "run")]) == 2
    assert "no-such-plate-v1" in capsys.readouterr().err


def test_the_parser_lists_the_planners_the_planner_has() -> None:
    from explore.planner import PLANNERS
    from gwogm.explore_cmds import PLANNERS as LISTED

    assert LISTED == PLANNERS
