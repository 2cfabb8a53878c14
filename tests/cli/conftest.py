"""Small datasets and maps for the command-line tests (simulated once a session)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from cli_helpers import SMALL

from gwogm.cli import main


@pytest.fixture(scope="session")
def small_dataset_master(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("small") / "d.h5"
    argv = ["simulate", "paper-lab-plate-v1", "-o", str(out), "--quiet", "--workers", "1"]
    assert main([*argv, *SMALL]) == 0
    return out


@pytest.fixture(scope="session")
def small_map_master(small_dataset_master: Path) -> Path:
    out = small_dataset_master.with_name("m.h5")
    assert main(["map", str(small_dataset_master), "-o", str(out)]) == 0
    return out


@pytest.fixture
def work(tmp_path: Path, small_dataset_master: Path, small_map_master: Path) -> Path:
    """A folder with its own copies of the small dataset ``d.h5`` and its map ``m.h5``
    (the map's recorded dataset is the master copy, unchanged by any test)."""
    shutil.copy(small_dataset_master, tmp_path / "d.h5")
    shutil.copy(small_map_master, tmp_path / "m.h5")
    return tmp_path
