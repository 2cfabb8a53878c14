"""The examples in docs/scenarios.md load, and the documented tables match the model."""

from __future__ import annotations

import re
import tomllib
import warnings
from dataclasses import fields
from pathlib import Path

import pytest
import trimesh
from shapely.geometry import Polygon

import scenarios
from gwogm.cli import main
from scenarios._loader import TABLES

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"
TEXT = DOC.read_text(encoding="utf-8")
EXAMPLES = re.findall(r"```toml\n(.*?)```", TEXT, flags=re.S)


def test_there_are_examples() -> None:
    assert len(EXAMPLES) >= 3


@pytest.mark.parametrize("text", EXAMPLES, ids=[tomllib.loads(t)["id"] for t in EXAMPLES])
def test_example_loads_without_warnings(text: str, tmp_path: Path) -> None:
    # the drawing example reads plate.dxf next to the scenario: a 1 x 1 m square
    (tmp_path / "plate.dxf").write_text(
        trimesh.load_path(Polygon([(0, 0), (1, 0), (1, 1), (0, 1)])).export(file_type="dxf")
    )
    path = tmp_path / f"{tomllib.loads(text)['id']}.toml"
    path.write_text(text, encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = scenarios.load(path)
    assert scenarios.loads(scenarios.to_toml(s)) == s


def test_every_key_is_documented() -> None:
    for table, (cls, _attr) in TABLES.items():
        for f in fields(cls):
            if f.name == "source":
                continue
            assert f"| `{f.name}` |" in TEXT, f"{table}.{f.name} missing from {DOC.name}"
        assert f"[{table}]" in TEXT


def test_documented_error_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "my-plate-v1.toml"
    path.write_text(EXAMPLES[0], encoding="utf-8")
    assert main(["scenario", "show", str(path), "--set", "noise.snrdb=30"]) == 2
    err = capsys.readouterr().err.strip()
    documented = "gwogm: error: my-plate-v1.toml: key 'noise.snrdb': unknown key (did you mean"
    assert err.replace(str(tmp_path) + "/", "").startswith(documented)
