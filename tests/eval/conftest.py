"""Full pipeline runs shared by the eval tests (each scenario simulated once a session)."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def lab_run(tmp_path_factory: pytest.TempPathFactory):
    """``gwogm run paper-lab-plate-v1`` in full (seed 0), with plots and report."""
    from eval.run import run

    return run("paper-lab-plate-v1", tmp_path_factory.mktemp("lab"), seed=0, progress=False)


@pytest.fixture(scope="session")
def fea_run(tmp_path_factory: pytest.TempPathFactory):
    """``gwogm run paper-fea-plate-v1`` in full (seed 0), without plots."""
    from eval.run import run

    out: Path = tmp_path_factory.mktemp("fea")
    return run("paper-fea-plate-v1", out, seed=0, progress=False, plots=False, report=False)


@pytest.fixture(scope="session")
def lab_v2_run(tmp_path_factory: pytest.TempPathFactory):
    """``gwogm run paper-lab-plate-v2`` in full (seed 0, every error source), no plots."""
    from eval.run import run

    out: Path = tmp_path_factory.mktemp("lab-v2")
    return run("paper-lab-plate-v2", out, seed=0, progress=False, plots=False, report=False)
