"""Class 8: a run that would not fit in memory is refused up front, with one line.

The estimates (:mod:`gwsim.budget`, :mod:`ogm.budget`) are made from the scenario or the
dataset header before any output is opened; ``--max-memory`` moves the bound.
"""

from __future__ import annotations

import time

import pytest
from cli_helpers import SMALL, one_error_line, snapshot

from gwogm.cli import main


@pytest.mark.parametrize(
    "sets",
    [
        ["acquisition.duration=10"],  # exactly at the validator's 1e8-sample limit
        ["acquisition.sample_rate=5e10"],
    ],
)
def test_simulate_beyond_memory_is_refused_before_work(tmp_path, capsys, sets):
    argv = ["simulate", "paper-lab-plate-v1", "-o", str(tmp_path / "d.h5"), "--quiet"]
    for s in sets:
        argv += ["--set", s]
    t0 = time.monotonic()
    assert main(argv) == 2
    one_error_line(capsys.readouterr().err, "needs about", "GiB", "max_memory")
    assert time.monotonic() - t0 < 20
    assert list(tmp_path.iterdir()) == []


def test_max_memory_moves_the_bound(tmp_path, capsys, monkeypatch):
    import gwsim

    monkeypatch.setattr(gwsim, "simulate_dataset", lambda s, path, **kw: path)
    argv = ["simulate", "paper-lab-plate-v1", "-o", str(tmp_path / "d.h5"), "--quiet", *SMALL]
    assert main([*argv, "--max-memory", "1M"]) == 2
    one_error_line(capsys.readouterr().err, "needs about", "1 MiB")
    assert main([*argv, "--max-memory", "4G"]) == 0
    assert list(tmp_path.iterdir()) == []


def test_map_beyond_memory_is_refused_and_writes_nothing(work, capsys):
    before = snapshot(work)
    argv = ["map", str(work / "d.h5"), "-o", str(work / "m.h5"), "--png", str(work / "m.png")]
    assert main([*argv, "--max-memory", "1M"]) == 2
    one_error_line(capsys.readouterr().err, "mapping", "needs about")
    assert snapshot(work) == before
    # a finer grid is what makes a map large
    assert main([*argv[:4], "--resolution", "1e-6"]) == 2
    one_error_line(capsys.readouterr().err)
    assert snapshot(work) == before


def test_the_bound_refuses_what_the_sample_limit_lets_through():
    """At the scenario validator's MAX_SAMPLES, even one arrangement, one receiver and
    one process are over the default bound: the validator's cap and the budget agree."""
    import scenarios
    from gwcore.resources import DEFAULT_BOUND
    from gwsim.budget import simulate_memory
    from scenarios._validate import MAX_SAMPLES

    s = scenarios.load(
        "paper-lab-plate-v1",
        {
            "acquisition.duration": MAX_SAMPLES / 10e6,
            "robot.arrangements_deg": [0.0],
        },
    )
    assert s.acquisition.sample_rate * s.acquisition.duration == MAX_SAMPLES
    assert simulate_memory(s, workers=1) > DEFAULT_BOUND
    small = scenarios.load("paper-lab-plate-v1")
    assert simulate_memory(small, workers=2) < DEFAULT_BOUND / 100
