"""``gwogm slam``: its outputs, its truth-free input, its errors (exit 2)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

import ogm
from gwogm.cli import main

pytest.importorskip("gtsam")
pytest.importorskip("evo")

import gwslam  # noqa: E402
from gwogm import slam_cmds  # noqa: E402


@pytest.fixture(scope="module")
def slammed(biased_loop: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("slam-cli")
    assert main(["slam", str(biased_loop), "-o", str(out / "map.h5"), "--png",
                 str(out / "map.png")]) == 0  # fmt: skip
    return out


def test_outputs_map_trajectory_and_walls(slammed: Path, biased_loop: Path) -> None:
    m = ogm.read_map(slammed / "map.h5")
    assert m.slam_pose is not None and m.slam_sigma is not None
    assert m.slam_backend == "gtsam"
    tum = gwslam.read_tum(slammed / "map.tum")
    assert np.allclose(tum[:, :2], m.slam_pose[:, :2], atol=1e-8)
    assert m.walls is not None and len(m.walls) >= 4  # the rectangle's edges
    assert (slammed / "map.png").stat().st_size > 0
    # the map's echo table sits at the corrected poses
    ds = ogm.read_dataset(biased_loop)
    at = gwslam.reposition(m.echoes, type(ds)(**{**ds.__dict__, "pose": m.slam_pose}))
    assert np.array_equal(at.x, m.echoes.x) and np.array_equal(at.y, m.echoes.y)


def test_the_map_file_without_slam_still_reads(slammed: Path, biased_loop: Path) -> None:
    assert main(["map", str(biased_loop), "-o", str(slammed / "plain.h5")]) == 0
    with h5py.File(slammed / "plain.h5") as f:
        assert "slam" not in f
    assert ogm.read_map(slammed / "plain.h5").slam_pose is None


def test_score_gains_the_trajectory_block(slammed: Path) -> None:
    assert main(["score", str(slammed / "map.h5"), "--json", str(slammed / "s.json")]) == 0
    s = json.loads((slammed / "s.json").read_text())
    assert set(s["pose"]) == {"final_drift_m", "rms_drift_m", "max_drift_m",
                              "final_heading_drift_deg"}  # fmt: skip
    tr = s["trajectory"]
    for block in (tr, tr["odometry"]):
        assert set(block["ape"]) == {"translation", "heading"}
        assert set(block["ape"]["translation"]) == {"rmse_mm", "median_mm", "max_mm"}
        assert set(block["rpe"]["heading"]) == {"rmse_deg", "median_deg", "max_deg"}
    assert (
        tr["ape"]["translation"]["rmse_mm"] < 0.2 * tr["odometry"]["ape"]["translation"]["rmse_mm"]
    )


def test_truth_is_never_read_and_the_result_is_bit_identical(
    slammed: Path, biased_loop: Path, tmp_path: Path
) -> None:
    """The dataset without ``/truth`` gives the same poses, to the bit (and so does a
    second run)."""
    bare = tmp_path / "bare.h5"
    shutil.copy(biased_loop, bare)
    with h5py.File(bare, "a") as f:
        del f["truth"]
    res = gwslam.slam(ogm.read_dataset(bare))
    assert np.array_equal(res.poses, ogm.read_map(slammed / "map.h5").slam_pose)


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--backend", "kalman"], "invalid choice"),
        (["--backend", "pf", "--noise", "estimated"], "--noise estimated"),
        (["--seed", "1"], "--backend pf"),
        (["--backend", "pf", "--particles", "1"], "--particles"),
        (["--range-sigma", "-1"], "--range-sigma"),
        (["--odometry-heading-deg", "nan"], "--odometry-heading-deg"),
        (["--noise", "guessed"], "invalid choice"),
    ],
)
def test_bad_options_exit_2(
    extra: list[str], needle: str, biased_loop: Path, tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    assert main(["slam", str(biased_loop), "-o", str(tmp_path / "m.h5"), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]
    assert not (tmp_path / "m.h5").exists()


def test_missing_dataset_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["slam", str(tmp_path / "none.h5"), "-o", str(tmp_path / "m.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "none.h5" in err[0]


def test_a_broken_slam_group_is_a_format_error(
    slammed: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.h5"
    shutil.copy(slammed / "map.h5", bad)
    with h5py.File(bad, "a") as f:
        del f["slam/pose"]
        f["slam/pose"] = np.zeros((3, 2))
    assert main(["score", str(bad)]) == 2
    assert "'slam/pose'" in capsys.readouterr().err


def test_the_cli_offers_the_library_backends() -> None:
    assert slam_cmds.BACKENDS == gwslam.BACKENDS
    assert slam_cmds.NOISE == gwslam.params.NOISE
