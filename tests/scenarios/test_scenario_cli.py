"""``gwogm scenarios``, ``gwogm scenario show`` and ``gwogm scenario export`` through
:func:`gwogm.cli.main`: exit codes, one-line errors, and no file left behind."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import pytest
import trimesh
from scenario_helpers import base_doc

import scenarios
from gwogm.cli import main


def _one_error_line(err: str, *needles: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("gwogm: error: ")
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0]


def test_list(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    ids = [line.split()[0] for line in out.splitlines()]
    assert ids == scenarios.builtin_ids()
    assert len(ids) == 8


def test_show_prints_parseable_toml(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenario", "show", "paper-lab-plate-v1", "--set", "noise.snr_db=36"]) == 0
    out = capsys.readouterr().out
    doc = tomllib.loads(out)
    for table in (
        "material",
        "plate",
        "weld",
        "transducer",
        "excitation",
        "acquisition",
        "noise",
        "robot",
    ):
        assert table in doc
    s = scenarios.loads(out)
    assert s == scenarios.load("paper-lab-plate-v1", {"noise.snr_db": 36})
    assert "outline = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]" in out


def test_show_a_file(write_doc: Any, capsys: pytest.CaptureFixture[str]) -> None:
    p = write_doc(base_doc())
    assert main(["scenario", "show", str(p)]) == 0
    assert scenarios.loads(capsys.readouterr().out) == scenarios.load(p)


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (
            ["scenario", "show", "paper-lab-plate-v9"],
            ["did you mean paper-lab-plate-v3, paper-lab-plate-v2"],
        ),
        (
            ["scenario", "show", "paper-lab-plate-v1", "--set", "noise.snrdb=3"],
            ["'noise.snrdb'", "did you mean 'snr_db'"],
        ),
        (["scenario", "show", "paper-lab-plate-v1", "--set", "noise.snr_db"], ["key=value"]),
        (["scenario", "show", "nowhere/x.toml"], ["does not exist"]),
    ],
)
def test_show_bad_input(
    argv: list[str], needles: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    _one_error_line(cap.err, *needles)


def test_unknown_action_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenario", "frobnicate"]) == 2  # returned, not raised: main owns exits
    _one_error_line(capsys.readouterr().err, "invalid choice")


def test_show_invalid_file(write_doc: Any, capsys: pytest.CaptureFixture[str]) -> None:
    doc = base_doc()
    doc["plate"]["holes"] = [[[2, 2], [3, 2], [3, 3], [2, 3]]]
    p = write_doc(doc)
    assert main(["scenario", "show", str(p)]) == 2
    _one_error_line(capsys.readouterr().err, str(p), "'plate.holes[0]'")


def test_export(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dxf, stl = tmp_path / "plate.dxf", tmp_path / "plate.stl"
    assert (
        main(["scenario", "export", "paper-fea-plate-v1", "--dxf", str(dxf), "--stl", str(stl)])
        == 0
    )
    s = scenarios.load("paper-fea-plate-v1")
    mesh = trimesh.load(stl, force="mesh")
    assert mesh.is_watertight
    area = scenarios.plate_polygon(s.plate).area  # 1.2 - 0.3^2/2 - 0.04 = 1.115 m^2
    assert area == pytest.approx(1.2 * 1.0 - 0.3 * 0.3 / 2 - 0.2 * 0.2)
    assert mesh.volume == pytest.approx(area * 0.01, rel=1e-6)
    from scenarios.outline_io import read_outline

    outline, holes = read_outline(dxf, src="t")
    assert len(holes) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plate.dxf", "plate.stl"]
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "needles"),
    [
        (["--set", "plate.thickness=0"], ["'plate.thickness'", "positive"]),
        (["--set", "plate.thicknes=0.02"], ["did you mean 'thickness'"]),
        (["--stl", "{tmp}/missing/plate.stl"], ["--stl", "does not exist"]),
    ],
)
def test_export_bad_input_writes_nothing(
    tmp_path: Path, extra: list[str], needles: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    argv = ["scenario", "export", "paper-fea-plate-v1", "--dxf", str(out / "plate.dxf")]
    argv += [a.replace("{tmp}", str(out)) for a in extra]
    assert main(argv) == 2
    _one_error_line(capsys.readouterr().err, *needles)
    assert list(out.iterdir()) == []


def test_export_needs_a_target(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenario", "export", "paper-fea-plate-v1"]) == 2
    _one_error_line(capsys.readouterr().err, "--dxf")
