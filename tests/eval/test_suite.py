"""The benchmark suite harness (eval.suite, gwogm suite; issue 17 items 2-4).

A two-plate manifest of small generated plates (11 and 21 poses) keeps it fast. Outside
truths: a map made by rasterising the true reflectors (eval.map_scores.rasterise_segments
on the dataset's truth) must score F1 = precision = recall = 1 by the definitions of
docs/evaluation.md, a map with no occupied cell recall 0; the datasets' SHA-256 for
bit-identical output; gwogm's own ``wall`` mapper for the user's python: mapper that
calls it.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from eval import suite as S
from gwcore.hashing import sha256_file

#: Two small plates of generator v1: a 0-hole 0-weld T shape and a convex plate.
SEEDS = (100053, 100018)


def _manifest(folder: Path) -> Path:
    p = folder / "tiny-suite-v1.toml"
    p.write_text(
        'id = "tiny-suite-v1"\ngenerator_version = 1\n'
        f"[splits]\nsmoke = [{SEEDS[0]}, {SEEDS[1]}]\none = [{SEEDS[0]}]\n",
        encoding="utf-8",
    )
    return p


@pytest.fixture(scope="module")
def suite_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("suite")
    out = root / "smoke"
    S.generate_suite(_manifest(root), "smoke", out, workers=2, progress=False)
    return out


def test_shipped_manifest_loads_with_its_split_sizes() -> None:
    s = S.load_suite("gwogm-suite-v1")
    assert {k: len(v) for k, v in s.splits.items()} == {"smoke": 5, "dev": 20, "test": 50}
    seeds = [x for v in s.splits.values() for x in v]
    assert len(seeds) == len(set(seeds))  # no plate in two splits
    with pytest.raises(S.EvalInputError, match="no split"):
        S.generate_suite("gwogm-suite-v1", "nope", "unused", progress=False)


def test_index_lists_every_plate_with_hashes(suite_dir: Path) -> None:
    idx = S.read_index(suite_dir)
    assert idx["complete"] and [e["seed"] for e in idx["plates"]] == list(SEEDS)
    for e in idx["plates"]:
        assert sha256_file(suite_dir / e["dataset"]) == e["dataset_sha256"]
        text = (suite_dir / e["scenario"]).read_text(encoding="utf-8")
        import hashlib

        assert hashlib.sha256(text.encode()).hexdigest() == e["scenario_sha256"]
        assert e["features"]["outline"] in ("t-shape", "convex")


def test_outputs_do_not_depend_on_workers_and_resume_skips(suite_dir: Path, tmp_path: Path) -> None:
    one = tmp_path / "one"
    S.generate_suite(_manifest(tmp_path), "smoke", one, workers=1, progress=False)
    for name in ["index.json"] + [f"{S.plate_id(s)}.h5" for s in SEEDS]:
        assert sha256_file(one / name) == sha256_file(suite_dir / name), name
    # resume: an intact plate is not simulated again, a damaged one is
    h5 = [one / f"{S.plate_id(s)}.h5" for s in SEEDS]
    before = h5[0].stat().st_mtime_ns
    with open(h5[1], "r+b") as f:
        f.seek(-8, 2)
        f.write(b"garbage!")
    S.generate_suite(_manifest(tmp_path), "smoke", one, workers=1, progress=False)
    assert h5[0].stat().st_mtime_ns == before
    assert sha256_file(h5[1]) == sha256_file(suite_dir / h5[1].name)
    # a plate killed mid-way (its .part left, no index entry) is redone, same bytes
    h5[1].rename(h5[1].with_name(h5[1].name + ".part"))
    S.generate_suite(_manifest(tmp_path), "smoke", one, workers=1, progress=False)
    assert sha256_file(h5[1]) == sha256_file(suite_dir / h5[1].name)
    assert not h5[1].with_name(h5[1].name + ".part").exists()
    with pytest.raises(S.EvalInputError, match="holds split"):
        S.generate_suite(_manifest(tmp_path), "one", one, workers=1, progress=False)


def _write_map(dataset: Path, path: Path, occupied: bool) -> None:
    """A 2 mm map over the plate: the rasterised true reflectors (log-odds +5) or
    nothing (all 0 = unknown)."""
    import ogm
    from eval.map_scores import Grid, rasterise_segments
    from eval.truth import truth_from_dataset
    from gwcore.map_file import ECHO_DTYPES, MapContent, write_map_content

    ds = ogm.read_dataset(dataset)
    truth = truth_from_dataset(ds)
    seg = truth.segments
    lo = np.minimum(seg[:, :2], seg[:, 2:]).min(axis=0) - 0.05
    hi = np.maximum(seg[:, :2], seg[:, 2:]).max(axis=0) + 0.05
    res = 0.002
    shape = (int(np.ceil((hi[1] - lo[1]) / res)), int(np.ceil((hi[0] - lo[0]) / res)))
    grid = Grid((float(lo[0]), float(lo[1])), res, shape)
    log_odds = np.zeros(shape, dtype=np.float32)
    if occupied:
        log_odds[rasterise_segments(seg, grid)] = 5.0
    echoes = {k: np.zeros(0, dtype=dt) for k, dt in ECHO_DTYPES.items()}
    write_map_content(
        MapContent(log_odds, grid.origin, res, echoes, {}, str(dataset), sha256_file(dataset)),
        path,
    )


def test_perfect_map_scores_one_blank_zero_missing_fails(suite_dir: Path, tmp_path: Path) -> None:
    maps = tmp_path / "maps"
    maps.mkdir()
    first, second = (S.plate_id(s) for s in SEEDS)
    _write_map(suite_dir / f"{first}.h5", maps / f"{first}.h5", occupied=True)
    res = S.score_suite(suite_dir, maps, mapper="truth")
    ok, missing = res.rows
    assert ok["status"] == "ok"
    assert ok["f1"] == pytest.approx(1.0) and ok["precision"] == pytest.approx(1.0)
    assert ok["recall_outer"] == pytest.approx(1.0)
    assert missing["status"] == "failed: no map" and missing["f1"] == 0.0
    summary = S.summarise(res)
    assert summary["failures"] == 1 and summary["f1"]["median"] == pytest.approx(0.5)
    _write_map(suite_dir / f"{first}.h5", maps / f"{first}.h5", occupied=False)
    blank = S.score_suite(suite_dir, maps, mapper="blank").rows[0]
    assert blank["status"] == "ok" and blank["f1"] == 0.0 and blank["recall"] == 0.0


def test_python_mapper_is_run_and_scored(
    suite_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "my_mapper.py").write_text(
        "import ogm\n\n\n"
        "def wall(dataset_path, map_path):\n"
        "    ogm.map_file(dataset_path, map_path, model='wall')\n\n\n"
        "def broken(dataset_path, map_path):\n"
        "    raise RuntimeError('nope')\n",
        encoding="utf-8",
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    name, _ = S.resolve_mapper("python:my_mapper:wall")
    assert name == "my_mapper.wall"
    maps = tmp_path / "maps-user"
    status = S.run_mapper(suite_dir, "python:my_mapper:wall", maps, progress=False)
    user = S.score_suite(suite_dir, maps, mapper=name, errors=status)
    ref_maps = tmp_path / "maps-wall"
    S.run_mapper(suite_dir, "wall", ref_maps, progress=False)
    ref = S.score_suite(suite_dir, ref_maps, mapper="wall")
    for a, b in zip(user.rows, ref.rows, strict=True):  # the same maps, the same scores
        assert a["status"] == b["status"] == "ok"
        assert a["f1"] == b["f1"] and 0 < a["f1"] <= 1
    bad = tmp_path / "maps-bad"
    status = S.run_mapper(suite_dir, "python:my_mapper:broken", bad, progress=False)
    rows = S.score_suite(suite_dir, bad, mapper="broken", errors=status).rows
    assert all(r["status"] == "failed: RuntimeError: nope" for r in rows)
    out = S.write_leaderboard([user, ref], tmp_path / "board")
    doc = json.loads(out["json"].read_text(encoding="utf-8"))
    assert [m["mapper"] for m in doc["mappers"]] == ["my_mapper.wall", "wall"]
    assert "| wall | 2 | 0 |" in out["md"].read_text(encoding="utf-8")
    assert out["png"].stat().st_size > 0
    assert len(out["csv"].read_text(encoding="utf-8").splitlines()) == 1 + 2 * len(SEEDS)
    # the table grows: a second call with another mapper keeps the first ones
    S.write_leaderboard([S.MapperResult("x", rows)], tmp_path / "board")
    doc = json.loads(out["json"].read_text(encoding="utf-8"))
    assert [m["mapper"] for m in doc["mappers"]] == ["my_mapper.wall", "wall", "x"]
    assert doc["mappers"][2]["failures"] == 2 and not math.isnan(doc["mappers"][2]["f1"]["median"])


def test_bad_mapper_specs_are_refused() -> None:
    for spec in ("nope", "python:", "python:json", "python:json:no_such", "python:no_mod_x:f"):
        with pytest.raises(S.EvalInputError):
            S.resolve_mapper(spec)


def test_cli_exit_codes_and_score_of_an_empty_map_folder(
    suite_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from gwogm.cli import main

    assert main(["suite", "generate", "no-such-suite", "--split", "dev", "-o", "x"]) == 2
    assert main(["suite", "run", str(suite_dir), "--mapper", "bogus"]) == 2
    assert main(["suite", "score", str(suite_dir), "--maps", str(tmp_path / "none")]) == 2
    assert main(["suite", "score", str(tmp_path), "--maps", str(tmp_path)]) == 2  # no index
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 4 and all(e.startswith("gwogm: error: ") for e in err)
    empty = tmp_path / "empty"
    empty.mkdir()
    board = tmp_path / "board"
    assert main(["suite", "score", str(suite_dir), "--maps", str(empty), "-o", str(board)]) == 0
    doc = json.loads((board / "leaderboard.json").read_text(encoding="utf-8"))
    assert doc["mappers"][0]["failures"] == len(SEEDS)  # a missing map is a failure


def test_the_documented_mapper_example_runs(
    suite_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """docs/suite.md's ten-line mapper, taken from the page, runs and scores."""
    text = (Path(__file__).parents[2] / "docs" / "suite.md").read_text(encoding="utf-8")
    code = text.split("## Your own mapper", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    assert len(code.strip().splitlines()) <= 10
    (tmp_path / "doc_mapper.py").write_text(code, encoding="utf-8")  # a fresh module name
    monkeypatch.syspath_prepend(str(tmp_path))
    maps = tmp_path / "maps"
    status = S.run_mapper(suite_dir, "python:doc_mapper:map_plate", maps, progress=False)
    rows = S.score_suite(suite_dir, maps, mapper="doc", errors=status).rows
    assert all(r["status"] == "ok" and 0 < r["f1"] <= 1 for r in rows)


def _h5_content(path: Path) -> dict[str, Any]:
    """Every dataset's values and every attribute of an HDF5 file, by name."""
    import h5py

    out: dict[str, Any] = {}
    with h5py.File(path, "r") as f:
        out["/attrs"] = {k: repr(v) for k, v in f.attrs.items()}

        def visit(name: str, obj: Any) -> None:
            out[name + "/attrs"] = {k: repr(v) for k, v in obj.attrs.items()}
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]

        f.visititems(visit)
    return out


def test_dask_executor_gives_the_same_datasets(suite_dir: Path, tmp_path: Path) -> None:
    """Whole plates as dask tasks on a 2-worker LocalCluster: the same scenarios and the
    same dataset contents (every array and attribute) as the process pool (the fixture's
    run). The HDF5 bytes are not compared: once in a full test run a dask-written file
    differed in layout (43 bytes longer, same content), cause not found (docs/suite.md)."""
    pytest.importorskip("distributed")
    out = tmp_path / "dask"
    S.generate_suite(_manifest(tmp_path), "smoke", out, workers=2, executor="dask", progress=False)
    for s in SEEDS:
        name = S.plate_id(s)
        assert (out / f"{name}.toml").read_bytes() == (suite_dir / f"{name}.toml").read_bytes()
        a, b = _h5_content(out / f"{name}.h5"), _h5_content(suite_dir / f"{name}.h5")
        assert a.keys() == b.keys(), name
        for k in a:
            if isinstance(a[k], np.ndarray):
                assert np.array_equal(a[k], b[k]), (name, k)
            else:
                assert a[k] == b[k], (name, k)
    ia, ib = S.read_index(out), S.read_index(suite_dir)
    for doc in (ia, ib):
        for p in doc["plates"]:
            p.pop("dataset_sha256")
    assert ia == ib


def test_cmd_mapper_runs_gwogm_map_and_a_failing_command_fails(
    suite_dir: Path, tmp_path: Path
) -> None:
    """``cmd:`` runs a program per plate; ``gwogm map --model wall`` as one gives the
    scores of the shipped ``wall`` mapper (the same maps)."""
    import sys

    spec = f"cmd:{sys.executable} -m gwogm map {{dataset}} -o {{map}} --model wall"
    name, _ = S.resolve_mapper(spec)
    assert name.startswith("cmd-python")
    maps = tmp_path / "maps"
    status = S.run_mapper(suite_dir, spec, maps, progress=False)
    rows = S.score_suite(suite_dir, maps, mapper=name, errors=status).rows
    ref_maps = tmp_path / "ref"
    S.run_mapper(suite_dir, "wall", ref_maps, progress=False)
    ref = S.score_suite(suite_dir, ref_maps, mapper="wall").rows
    assert [r["f1"] for r in rows] == [r["f1"] for r in ref]
    bad = f"cmd:{sys.executable} -c 'raise SystemExit(3)' {{dataset}} {{map}}"
    status = S.run_mapper(suite_dir, bad, tmp_path / "bad", progress=False)
    assert all("CalledProcessError" in (s["error"] or "") for s in status.values())
    with pytest.raises(S.EvalInputError, match="needs"):
        S.resolve_mapper("cmd:true")


def test_an_incomplete_suite_is_not_scored(suite_dir: Path, tmp_path: Path) -> None:
    part = tmp_path / "part"
    part.mkdir()
    doc = json.loads((suite_dir / "index.json").read_text(encoding="utf-8"))
    doc["plates"], doc["complete"] = doc["plates"][:1], False
    (part / "index.json").write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(S.EvalInputError, match="1 of 2 plates"):
        S.score_suite(part, tmp_path, mapper="x")


def test_leaderboard_keeps_only_mappers_of_the_same_suite(tmp_path: Path) -> None:
    row = {"plate": "p", "seed": 0, "status": "ok", "f1": 0.5, "precision": 0.5,
           "recall": 0.5, "range_sigma_mm": 1.0, "recall_outer": 0.5, "recall_hole": 0.0,
           "recall_cut": math.nan, "recall_weld": math.nan}  # fmt: skip
    S.write_leaderboard([S.MapperResult("a", [row])], tmp_path, title="suite A")
    S.write_leaderboard([S.MapperResult("b", [row])], tmp_path, title="suite A")
    doc = json.loads((tmp_path / "leaderboard.json").read_text(encoding="utf-8"))
    assert [m["mapper"] for m in doc["mappers"]] == ["a", "b"]
    assert doc["mappers"][0]["per_feature_recall"]["cut"]["n"] == 0
    S.write_leaderboard([S.MapperResult("c", [row])], tmp_path, title="suite B")
    doc = json.loads((tmp_path / "leaderboard.json").read_text(encoding="utf-8"))
    assert [m["mapper"] for m in doc["mappers"]] == ["c"]


def test_suite_baseline_gate_exits_1_on_a_regression(
    suite_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The medians go through the existing gate: a baseline written from perfect maps
    passes them again and fails a folder with no maps (F1 1 -> 0)."""
    from gwogm.cli import main

    maps = tmp_path / "perfect"
    maps.mkdir()
    for s in SEEDS:
        name = S.plate_id(s)
        _write_map(suite_dir / f"{name}.h5", maps / f"{name}.h5", occupied=True)
    board = tmp_path / "board"
    args = ["suite", "score", str(suite_dir), "--name", "m", "-o", str(board)]
    assert main([*args, "--maps", str(maps)]) == 0
    scores = board / "scores-m.json"
    assert json.loads(scores.read_text(encoding="utf-8"))["map"]["f1"] == pytest.approx(1.0)
    base = tmp_path / "base.json"
    assert main(["baseline", "write", str(scores), "-o", str(base)]) == 0
    assert main([*args, "--maps", str(maps), "--baseline", str(base)]) == 0
    empty = tmp_path / "empty"
    empty.mkdir()
    capsys.readouterr()
    assert main([*args, "--maps", str(empty), "--baseline", str(base)]) == 1
    assert "map.f1: 0 (baseline 1" in capsys.readouterr().err
    two = ["suite", "run", str(suite_dir), "--mapper", "cone", "--mapper", "wall"]
    assert main([*two, "--baseline", str(base)]) == 2


def test_python_mapper_is_found_in_the_current_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """As ``python -m`` would: the console script's sys.path has no cwd of its own."""
    import sys

    (tmp_path / "cwd_mapper.py").write_text("def f(d, m):\n    pass\n", encoding="utf-8")
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", os.getcwd())])
    monkeypatch.chdir(tmp_path)
    name, f = S.resolve_mapper("python:cwd_mapper:f")
    assert name == "cwd_mapper.f" and callable(f)
