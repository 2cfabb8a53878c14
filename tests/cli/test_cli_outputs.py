"""Class 1: no command destroys an input or an earlier output.

Every output that resolves to an input (the same path, another spelling, a symbolic or
a hard link) is refused before the work; outputs appear together only when all were
written; a failure leaves what was there before, byte for byte, and nothing else.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from cli_helpers import one_error_line, snapshot

from gwogm.cli import main


def _spellings(work: Path, name: str) -> dict[str, str]:
    """Ways of naming ``work/name`` (created as links where needed)."""
    os.symlink(work / name, work / "sym.h5")
    os.link(work / name, work / "hard.h5")
    (work / "sub").mkdir()
    return {
        "same": str(work / name),
        "spelling": str(work / "sub" / ".." / name),
        "symlink": str(work / "sym.h5"),
        "hardlink": str(work / "hard.h5"),
    }


@pytest.mark.parametrize("how", ["same", "spelling", "symlink", "hardlink"])
def test_map_onto_its_dataset_is_refused(work, capsys, how):
    target = _spellings(work, "d.h5")[how]
    before = snapshot(work)
    assert main(["map", str(work / "d.h5"), "-o", target]) == 2
    one_error_line(capsys.readouterr().err, "is the input")
    assert snapshot(work) == before


@pytest.mark.parametrize("flag", ["--png", "--ros-map"])
def test_map_side_outputs_onto_the_dataset_are_refused(work, capsys, flag):
    data = work / "d.h5"
    target = str(work / "d.png") if flag == "--png" else str(work / "d")
    (work / "d.png").symlink_to(data)  # --png d.png is the dataset through a link
    os.link(data, work / "d.yaml")  # --ros-map d writes d.yaml: the dataset, hard-linked
    before = snapshot(work)
    assert main(["map", str(data), "-o", str(work / "new.h5"), flag, target]) == 2
    one_error_line(capsys.readouterr().err, "is the input")
    assert snapshot(work) == before


def test_failed_png_keeps_the_earlier_map(work, capsys):
    """``--png`` into a missing folder: refused before the work, the old map untouched."""
    before = snapshot(work)
    argv = ["map", str(work / "d.h5"), "-o", str(work / "m.h5"), "--png", "/missing/p.png"]
    assert main(argv) == 2
    one_error_line(capsys.readouterr().err, "/missing", "does not exist")
    assert snapshot(work) == before


def test_outputs_appear_together_or_not_at_all(work, capsys, monkeypatch):
    """The PNG writer fails after the map was written: neither appears, the old map
    stays, and no temporary is left."""
    import ogm

    def broken_png(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(ogm, "write_png", broken_png)
    before = snapshot(work)
    argv = ["map", str(work / "d.h5"), "-o", str(work / "m.h5"), "--png", str(work / "m.png")]
    assert main(argv) == 3
    assert capsys.readouterr().err.startswith("gwogm: internal error:")
    assert snapshot(work) == before


def test_two_outputs_onto_one_file_are_refused(work, capsys):
    before = snapshot(work)
    argv = ["map", str(work / "d.h5"), "-o", str(work / "x.png"), "--png", str(work / "x.png")]
    assert main(argv) == 2
    one_error_line(capsys.readouterr().err, "is also the output")
    assert snapshot(work) == before


@pytest.mark.parametrize("onto", ["map", "dataset"])
def test_score_json_onto_an_input_is_refused(work, capsys, onto):
    target = work / ("m.h5" if onto == "map" else "d.h5")
    before = snapshot(work)
    argv = ["score", str(work / "m.h5"), "--dataset", str(work / "d.h5"), "--json", str(target)]
    assert main(argv) == 2
    one_error_line(capsys.readouterr().err, "is the input")
    assert snapshot(work) == before


def test_score_json_onto_the_recorded_dataset_is_refused(work, small_dataset_master, capsys):
    """Without --dataset, the dataset the map records is an input too."""
    digest = snapshot(small_dataset_master.parent)
    assert main(["score", str(work / "m.h5"), "--json", str(small_dataset_master)]) == 2
    one_error_line(capsys.readouterr().err, "is the input")
    assert snapshot(small_dataset_master.parent) == digest


def test_simulate_onto_its_scenario_file_is_refused(tmp_path, capsys):
    assert main(["scenario", "show", "paper-lab-plate-v1"]) == 0
    scen = tmp_path / "s.toml"
    scen.write_text(capsys.readouterr().out)
    before = snapshot(tmp_path)
    assert main(["simulate", str(scen), "-o", str(scen), "--quiet"]) == 2
    one_error_line(capsys.readouterr().err, "is the input")
    assert snapshot(tmp_path) == before


def test_baseline_write_onto_its_input_is_refused(tmp_path, capsys):
    scores = tmp_path / "s.json"
    scores.write_text(json.dumps({"range": {"sigma_mm": 1.0}, "map": {"f1": 0.9}}))
    before = snapshot(tmp_path)
    assert main(["baseline", "write", str(scores), "-o", str(tmp_path / "." / "s.json")]) == 2
    one_error_line(capsys.readouterr().err, "is the input")
    assert snapshot(tmp_path) == before


def test_scenario_export_onto_its_scenario_is_refused(tmp_path, capsys):
    assert main(["scenario", "show", "paper-fea-plate-v1"]) == 0
    scen = tmp_path / "s.toml"
    scen.write_text(capsys.readouterr().out)
    before = snapshot(tmp_path)
    assert main(["scenario", "export", str(scen), "--stl", str(scen)]) == 2
    one_error_line(capsys.readouterr().err, "is the input")
    assert snapshot(tmp_path) == before


def test_outputs_respect_the_umask(work, capsys):
    old = os.umask(0o027)
    try:
        argv = ["map", str(work / "d.h5"), "-o", str(work / "new.h5"), "--ros-map"]
        assert main([*argv, str(work / "r")]) == 0
        scores = work / "s.json"
        assert main(["score", str(work / "new.h5"), "--json", str(scores)]) == 0
    finally:
        os.umask(old)
    for name in ("new.h5", "r.pgm", "r.yaml", "s.json"):
        assert (work / name).stat().st_mode & 0o777 == 0o640, name
    assert not [p for p in work.iterdir() if p.name.startswith(".")]


def test_replacing_a_file_keeps_its_permissions(work, capsys):
    os.chmod(work / "m.h5", 0o604)
    assert main(["map", str(work / "d.h5"), "-o", str(work / "m.h5")]) == 0
    assert (work / "m.h5").stat().st_mode & 0o777 == 0o604


def test_score_plots_folder_is_staged(work, capsys):
    plots = work / "plots"
    assert main(["score", str(work / "m.h5"), "--plots", str(plots)]) == 0
    assert sorted(p.name for p in plots.iterdir()) == [
        "arrangements.png",
        "map_truth.png",
        "range_histogram.png",
    ]
    assert not [p for p in work.iterdir() if p.name.startswith(".")]
