"""The CI regression gate over the benchmark suite: the ``smoke`` split of
``gwogm-suite-v1`` (five small generated plates, docs/suite.md) is generated, mapped by
the shipped mappers and checked against their stored baselines, so a change that lowers
the median F1 of either mapper by more than the baseline's tolerance fails ``make test``.

The baselines are ``eval/baselines/gwogm-suite-v1-smoke-<mapper>.json``, written by
``gwogm baseline write DIR/scores-<mapper>.json -o ... --tolerance map.f1=0.03`` on a
good commit (docs/suite.md, "The regression gate"). Regenerate them only when a change
of the mappers is meant to move their scores, and say so in the commit.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gwogm.cli import main

pytestmark = pytest.mark.slow

BASELINES = Path(__file__).resolve().parents[2] / "eval" / "baselines"
MAPPERS = ("wall", "cone")


@pytest.fixture(scope="module")
def smoke(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("smoke") / "gwogm-suite-v1-smoke"
    argv = ["suite", "generate", "gwogm-suite-v1", "--split", "smoke", "-o", str(folder)]
    assert main([*argv, "--workers", "2", "--quiet"]) == 0
    return folder


@pytest.mark.parametrize("mapper", MAPPERS)
def test_smoke_split_holds_its_baseline(smoke: Path, mapper: str) -> None:
    """Every smoke plate is mapped (no failure) and the mapper's medians pass the gate
    (exit 0; exit 1 would be a regression past the stored tolerance)."""
    base = BASELINES / f"gwogm-suite-v1-smoke-{mapper}.json"
    argv = ["suite", "run", str(smoke), "--mapper", mapper, "--workers", "2", "--quiet"]
    assert main([*argv, "--baseline", str(base)]) == 0
    board = json.loads((smoke / "leaderboard.json").read_text(encoding="utf-8"))
    text = json.dumps(board)
    assert mapper in text
    scores = json.loads((smoke / f"scores-{mapper}.json").read_text(encoding="utf-8"))
    assert scores["map"]["f1"] > 0.0


def test_wall_model_beats_the_cone_on_the_smoke_split() -> None:
    """The condition for the wall model being the default (issue 16), on the stored
    smoke medians: its F1 is higher than the paper's cone model's."""
    med = {
        m: json.loads((BASELINES / f"gwogm-suite-v1-smoke-{m}.json").read_text())["metrics"][
            "map.f1"
        ]["value"]
        for m in MAPPERS
    }
    assert med["wall"] > med["cone"], med
