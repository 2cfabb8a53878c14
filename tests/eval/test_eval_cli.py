"""``gwogm score`` / ``gwogm baseline write`` exit codes, the JSON contract and the gate.

Uses the session's full ``paper-lab-plate-v1`` run (conftest); each test copies what it
changes into its own folder.
"""

from __future__ import annotations

import json
import shutil

import pytest

from eval.scores import HISTOGRAM_KEYS, MAP_KEYS, RANGE_KEYS
from gwogm.cli import main

pytestmark = pytest.mark.slow


def test_scores_json_has_exactly_the_contract_keys(lab_run, tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(["score", str(lab_run.files["map"]), "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert list(doc["range"]) == list(RANGE_KEYS)
    assert list(doc["map"]) == list(MAP_KEYS)
    assert list(doc["range"]["histogram"]) == list(HISTOGRAM_KEYS)
    assert len(doc["range"]["histogram"]["counts"]) == 7
    assert sum(doc["range"]["histogram"]["counts"]) == doc["range"]["n"]
    assert set(doc["map"]["per_feature"]) == {"outer", "hole", "cut", "weld"}
    assert doc["map"]["per_feature"]["hole"] is None  # the lab plate has no hole: null
    assert "inputs" in doc and doc["inputs"]["scenario_id"] == "paper-lab-plate-v1"
    assert doc["inputs"]["dataset_sha256"] == lab_run.scored.omap.source_sha256
    assert "sigma" in capsys.readouterr().out


def test_run_folder_holds_every_output(lab_run):
    for name in ("data.h5", "map.h5", "map.png", "scores.json", "report.md",
                 "map_truth.png", "range_histogram.png", "arrangements.png"):  # fmt: skip
        assert (lab_run.files["map"].parent / name).is_file(), name
    report = lab_run.files["report"].read_text()
    assert "![range-error histogram](range_histogram.png)" in report
    assert "paper-lab-plate-v1" in report and "1.7 mm" in report


def _degraded_map(src, dst, keep=0.3):
    """Copy a map file and forget every occupied cell right of the first ``keep`` fraction
    of its columns (set to unknown): whole edges go missing, as when a mapper fails on
    part of a plate (dropping scattered cells would not do: the edge bands are several
    cells thick)."""
    import ogm
    from ogm.mapfile import write_map

    m = ogm.read_map(src)
    lo = m.log_odds.copy()
    right = lo[:, int(keep * lo.shape[1]) :]
    right[right > 0.62] = 0.0  # p >= 0.65 -> unknown
    from dataclasses import replace

    write_map(replace(m, log_odds=lo), dst)


def test_gate_passes_on_itself_and_fails_on_degraded_map(lab_run, tmp_path, capsys):
    base = tmp_path / "base.json"
    assert main(["baseline", "write", str(lab_run.files["scores"]), "-o", str(base)]) == 0
    assert main(["score", str(lab_run.files["map"]), "--baseline", str(base)]) == 0
    bad = tmp_path / "degraded.h5"
    _degraded_map(lab_run.files["map"], bad)
    capsys.readouterr()
    assert main(["score", str(bad), "--baseline", str(base)]) == 1
    err = capsys.readouterr().err
    assert "regressed: map.recall" in err and "regressed: map.f1" in err
    assert "range.sigma_mm" not in err  # the echoes are untouched


def test_tolerance_option_changes_the_gate(lab_run, tmp_path, capsys):
    bad = tmp_path / "degraded.h5"
    _degraded_map(lab_run.files["map"], bad, keep=0.97)
    base = tmp_path / "base.json"
    lax = ["--tolerance", "map.recall=0.5", "--tolerance", "map.f1=50%"]
    lax += ["--tolerance", "map.chamfer_mm=100%", "--tolerance", "map.hausdorff95_mm=100%"]
    lax += ["--tolerance", "map.per_feature.outer=0.5", "--tolerance", "map.precision=0.5"]
    assert main(["baseline", "write", str(lab_run.files["scores"]), "-o", str(base), *lax]) == 0
    doc = json.loads(base.read_text())
    assert doc["metrics"]["map.f1"]["rel"] == 0.5 and doc["metrics"]["map.f1"]["abs"] == 0.0
    assert main(["score", str(bad), "--baseline", str(base)]) == 0


def test_changed_or_missing_dataset_is_exit_2(lab_run, tmp_path, capsys):
    import ogm
    from ogm.mapfile import write_map

    data = tmp_path / "data.h5"
    shutil.copy(lab_run.files["data"], data)
    m = ogm.read_map(lab_run.files["map"])
    from dataclasses import replace

    mp = tmp_path / "map.h5"
    write_map(replace(m, source_dataset=str(data)), mp)
    assert main(["score", str(mp)]) == 0
    with open(data, "ab") as fh:  # change the dataset's bytes
        fh.write(b"\0")
    capsys.readouterr()
    assert main(["score", str(mp)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "has changed" in err and "Traceback" not in err
    data.unlink()
    assert main(["score", str(mp)]) == 2
    assert "not found" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["score", "/nonexistent/map.h5"], "no such map file"),
        (["baseline", "write", "/nonexistent/s.json", "-o", "b.json"], "no such scores file"),
        (["baseline", "write", "SCORES", "-o", "b.json", "--tolerance", "map.foo=1"],
         "unknown metric"),
        (["baseline", "write", "SCORES", "-o", "b.json", "--tolerance", "map.f1=x"],
         "not a number"),
        (["score", "MAP", "--baseline", "/nonexistent/b.json"], "no such baseline file"),
    ],
)  # fmt: skip
def test_bad_input_is_exit_2(lab_run, tmp_path, capsys, argv, message):
    argv = [
        {"SCORES": str(lab_run.files["scores"]), "MAP": str(lab_run.files["map"])}.get(a, a)
        for a in argv
    ]
    argv = [str(tmp_path / a) if a == "b.json" else a for a in argv]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_not_a_baseline_is_exit_2(lab_run, tmp_path, capsys):
    # a scores file is valid JSON but not a baseline
    assert main(["score", str(lab_run.files["map"]), "--baseline",
                 str(lab_run.files["scores"])]) == 2  # fmt: skip
    assert "not a gwogm baseline" in capsys.readouterr().err
