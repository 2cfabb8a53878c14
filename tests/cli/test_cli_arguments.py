"""Class 5: every argument is checked before the work, with one line naming the flag.

Numbers at parse time (argparse types); outputs where they are asked for (a folder for a
file, a file for a folder, an image type matplotlib cannot write); inputs for what they
are (a folder, an unreadable file); a dask scheduler that does not answer, fast.
"""

from __future__ import annotations

import os
import time

import pytest
from cli_helpers import SMALL, one_error_line, snapshot

from gwogm.cli import main

#: a simulate whose output folder is missing: harmless even where the flag is not checked
_SIM = ["simulate", "paper-lab-plate-v1", "-o", "/nonexistent/x.h5"]


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        ([*_SIM, "--seed", str(2**64)], ["--seed"]),
        ([*_SIM, "--seed", "-1"], ["--seed"]),
        ([*_SIM, "--workers", "0"], ["--workers"]),
        ([*_SIM, "--workers", "100000"],
         ["--workers"]),
        ([*_SIM, "--max-memory", "lots"],
         ["--max-memory"]),
        (["map", "{w}/d.h5", "-o", "{w}/x.h5", "--resolution", "inf"], ["--resolution"]),
        (["map", "{w}/d.h5", "-o", "{w}/x.h5", "--resolution", "0"], ["--resolution"]),
        (["map", "{w}/d.h5", "-o", "{w}/x.h5", "--threshold-db", "nan"], ["--threshold-db"]),
        (["map", "{w}/d.h5", "-o", "{w}/x.h5", "--echoes-per-direction", "1000000000"],
         ["--echoes-per-direction"]),
        (["map", "{w}/d.h5", "-o", "{w}/x.h5", "--echoes-per-direction", "1e9"],
         ["--echoes-per-direction"]),
        (["map", "{w}/d.h5", "-o", "{w}/x.h5", "--beta-deg", "120"], ["--beta-deg"]),
        (["map", "{w}/d.h5", "-o", "{w}/x.h5", "--png", "{w}/x.xyz"], ["--png", ".xyz"]),
        (["map", "{w}/d.h5", "-o", "{w}/x.h5", "--png", "{w}/x"], ["--png", "extension"]),
        (["plot", "ascan", "{w}/d.h5", "-o", "{w}/a.docx"], ["-o", ".docx"]),
        (["sweep", "paper-lab-plate-v1", "--frequencies", "1:1e9:1", "-o", "{w}/s.png"],
         ["--frequencies", "at most"]),
        (["validate", "--all", "-o", "{w}/v", "--spacing", "nan"], ["--spacing"]),
        (["run", "paper-lab-plate-v1", "-o", "{w}/r", "--seed", "1.5"], ["--seed"]),
    ],
)  # fmt: skip
def test_bad_numbers_and_types_are_refused_at_parse_time(work, capsys, argv, needles):
    before = snapshot(work)
    t0 = time.monotonic()
    assert main([a.replace("{w}", str(work)) for a in argv]) == 2
    one_error_line(capsys.readouterr().err, *needles)
    assert time.monotonic() - t0 < 20
    assert snapshot(work) == before


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["simulate", "paper-lab-plate-v1", "-o", "{w}/dir"], ["-o", "is a folder"]),
        (["map", "{w}/d.h5", "-o", "{w}/dir"], ["-o", "is a folder"]),
        (["map", "{w}/d.h5", "-o", "{w}/x.h5", "--png", "{w}/dir.png"], ["--png", "is a folder"]),
        (["score", "{w}/m.h5", "--json", "{w}/dir"], ["--json", "is a folder"]),
        (["score", "{w}/m.h5", "--plots", "{w}/file"], ["--plots", "is a file"]),
        (["baseline", "write", "{w}/s.json", "-o", "{w}/dir"], ["-o", "is a folder"]),
        (["run", "paper-lab-plate-v1", "-o", "{w}/file"], ["-o", "is a file"]),
        (["study", "paper-lab-plate-v1", "-o", "{w}/file", "--snr-db", "30"], ["is a file"]),
        (["map", "{w}/d.h5", "-o", "{w}/missing/x.h5"], ["does not exist"]),
        (["sweep", "paper-lab-plate-v1", "-o", "{w}/missing/s.png"], ["does not exist"]),
        (["map", "{w}/dir", "-o", "{w}/x.h5"], ["is a folder"]),
        (["score", "{w}/dir"], ["is a folder"]),
        (["plot", "bscan", "{w}/dir", "-o", "{w}/b.png"], ["is a folder"]),
    ],
)  # fmt: skip
def test_outputs_and_inputs_of_the_wrong_kind_are_refused_before_work(work, capsys, argv, needles):
    (work / "dir").mkdir()
    (work / "dir.png").mkdir()
    (work / "file").write_text("earlier output")
    (work / "s.json").write_text('{"range": {"sigma_mm": 1.0}, "map": {"f1": 0.9}}')
    before = snapshot(work)
    t0 = time.monotonic()
    assert main([a.replace("{w}", str(work)) for a in argv]) == 2
    one_error_line(capsys.readouterr().err, *needles)
    assert time.monotonic() - t0 < 20  # refused before any simulation or mapping
    assert snapshot(work) == before
    assert sorted(p.name for p in work.iterdir()) == [
        "d.h5", "dir", "dir.png", "file", "m.h5", "s.json"
    ]  # fmt: skip


def test_permission_error_is_reported_as_such(work, capsys, monkeypatch):
    """An unreadable dataset is "permission denied", not "not an HDF5 file" (os.access
    is faked: the tests may run as root, which reads everything)."""
    real = os.access
    data = str(work / "d.h5")
    monkeypatch.setattr(os, "access", lambda p, m, **k: False if str(p) == data else real(p, m))
    assert main(["map", data, "-o", str(work / "x.h5")]) == 2
    err = one_error_line(capsys.readouterr().err, "permission denied")
    assert "HDF5" not in err
    assert not (work / "x.h5").exists()


def test_unwritable_output_folder_is_refused(work, capsys, monkeypatch):
    real = os.access
    sub = work / "ro"
    sub.mkdir()
    monkeypatch.setattr(os, "access", lambda p, m, **k: False if str(p) == str(sub) else real(p, m))
    assert main(["map", str(work / "d.h5"), "-o", str(sub / "x.h5")]) == 2
    one_error_line(capsys.readouterr().err, "permission denied")
    assert list(sub.iterdir()) == []


def test_workers_beyond_the_poses_are_clamped(tmp_path, capsys, monkeypatch):
    """40 workers for 4 poses: 4 processes and one warning line."""
    import gwsim

    seen = {}

    def fake(s, path, **kw):
        seen.update(kw)
        return path

    monkeypatch.setattr(gwsim, "simulate_dataset", fake)
    argv = ["simulate", "paper-lab-plate-v1", "-o", str(tmp_path / "x.h5"), "--workers", "40"]
    with pytest.warns(UserWarning, match="--workers 40: only 4 task") as w:
        assert main([*argv, *SMALL]) == 0
    assert len(w) == 1 and "\n" not in str(w[0].message)
    assert seen["workers"] == 4


def test_unreachable_scheduler_fails_fast_and_leaves_nothing(tmp_path, capsys):
    t0 = time.monotonic()
    argv = ["simulate", "paper-lab-plate-v1", "-o", str(tmp_path / "x.h5"), "--quiet"]
    argv += ["--executor", "dask", "--scheduler", "tcp://127.0.0.1:9", *SMALL]
    assert main(argv) == 2
    one_error_line(capsys.readouterr().err, "--scheduler", "127.0.0.1:9")
    assert time.monotonic() - t0 < 15
    assert list(tmp_path.iterdir()) == []


def test_library_messages_name_parameters_not_flags():
    import scenarios
    from gwsim import simulate_dataset
    from gwsim.errors import SimulationInputError

    s = scenarios.load("paper-lab-plate-v1")
    for kw, name in (({"seed": -1}, "seed"), ({"workers": 0}, "workers"),
                     ({"executor": "mpi"}, "executor")):  # fmt: skip
        with pytest.raises(SimulationInputError) as e:
            simulate_dataset(s, "/nonexistent/x.h5", **kw)  # type: ignore[arg-type]
        assert str(e.value).startswith(f"{name} must") and "--" not in str(e.value)


def test_building_the_parser_imports_neither_the_mapper_nor_the_simulator() -> None:
    """``gwogm simulate`` (and every other command) pays only for what it runs: the parser
    of all the commands imports no ``ogm``, ``gwsim``, ``gwslam`` or ``explore`` (0.4 s of
    numba kernels each, measured with ``python -X importtime``)."""
    import subprocess
    import sys

    code = (
        "import sys; from gwogm.cli import build_parser; build_parser(); "
        "print(sorted(m for m in ('ogm', 'gwsim', 'gwslam', 'explore') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout
