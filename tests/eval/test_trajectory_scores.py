"""The ``trajectory`` score block equals evo's command-line result on the same files.

The outside truth is evo itself, run as a program (``evo_ape``, ``evo_rpe``) on the TUM
files gwslam writes; the block is computed in-process from the pose arrays.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("evo")

import eval.trajectory_scores as eval_traj  # noqa: E402
from eval.trajectory_scores import RPE_DELTA_M, trajectory_errors  # noqa: E402
from gwslam.tum import read_tum, write_tum  # noqa: E402

BIN = Path(sys.executable).parent


def _walk(seed: int, n: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """A crawler's loop and a drifted copy of it (random, seeded)."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 2 * np.pi, n)
    true = np.column_stack([0.7 * np.cos(s), 0.4 * np.sin(s), s + 0.5 * np.pi])
    est = true.copy()
    est[:, :2] += np.cumsum(rng.normal(0, 0.002, (n, 2)), axis=0)
    est[:, 2] += np.cumsum(rng.normal(0, 0.01, n))
    return true, est


def _evo(tool: str, args: list[str], tmp: Path) -> dict[str, float]:
    """evo's statistics of one run of ``tool`` (its --save_results archive)."""
    out = tmp / f"{tool}-{len(list(tmp.glob('*.zip')))}.zip"
    env = {**os.environ, "HOME": str(tmp), "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [str(BIN / tool), "tum", *map(str, args[:2]), *args[2:], "--save_results", str(out),
         "--no_warnings"],
        capture_output=True, text=True, env=env, cwd=tmp,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    with zipfile.ZipFile(out) as z:
        return {k: float(v) for k, v in json.loads(z.read("stats.json")).items()}


@pytest.mark.parametrize("seed", [0, 1])
def test_block_equals_evo_command_line(tmp_path: Path, seed: int) -> None:
    true, est = _walk(seed)
    ref_file, est_file = tmp_path / "truth.tum", tmp_path / "slam.tum"
    write_tum(true, ref_file)
    write_tum(est, est_file)
    wrapped = np.angle(np.exp(1j * est[:, 2]))
    assert np.allclose(read_tum(est_file), np.column_stack([est[:, :2], wrapped]), atol=1e-8)
    block = trajectory_errors(true, est)
    files = [str(ref_file), str(est_file)]
    rpe = ["--delta", str(RPE_DELTA_M), "--delta_unit", "m"]
    cases = [
        (block["ape"]["translation"], "mm", 1e3, "evo_ape", files + ["-r", "trans_part"]),
        (block["ape"]["heading"], "deg", 1.0, "evo_ape", files + ["-r", "angle_deg"]),
        (block["ape_aligned"]["translation"], "mm", 1e3, "evo_ape",
         files + ["-r", "trans_part", "-a"]),
        (block["ape_aligned"]["heading"], "deg", 1.0, "evo_ape", files + ["-r", "angle_deg", "-a"]),
        (block["rpe"]["translation"], "mm", 1e3, "evo_rpe", files + ["-r", "trans_part", *rpe]),
        (block["rpe"]["heading"], "deg", 1.0, "evo_rpe", files + ["-r", "angle_deg", *rpe]),
    ]  # fmt: skip
    for got, unit, scale, tool, args in cases:
        stats = _evo(tool, args, tmp_path)
        for key in ("rmse", "median", "max"):
            assert got[f"{key}_{unit}"] == pytest.approx(stats[key] * scale, rel=1e-9, abs=1e-12), (
                tool, args, key,
            )  # fmt: skip
    assert block["ape"]["translation"]["rmse_mm"] > 1.0  # the walk drifts: not a trivial zero


def _motion(angle: float, shift: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]]), np.asarray(shift, dtype=float)


def _moved(poses: np.ndarray, rot: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """Poses after ``x -> R x + t`` (headings turned by R's angle)."""
    out = poses.copy()
    out[:, :2] = poses[:, :2] @ rot.T + shift
    out[:, 2] += np.arctan2(rot[1, 0], rot[0, 0])
    return out


def test_rigid_alignment_recovers_a_known_motion() -> None:
    """Truth: the motion itself. An estimate that is the true loop moved by ``G`` is laid
    back by ``G^-1`` exactly, and that alignment gives evo's aligned APE of zero."""
    true, _ = _walk(0)
    rot, shift = _motion(np.radians(0.7), (0.012, -0.004))
    est = _moved(true, rot, shift)
    r, t = eval_traj.rigid_alignment(true, est)
    assert np.allclose(r, rot.T, atol=1e-9)
    assert np.allclose(t, -rot.T @ shift, atol=1e-9)
    block = trajectory_errors(true, est)
    assert block["ape"]["translation"]["rmse_mm"] > 5.0
    assert block["ape_aligned"]["translation"]["rmse_mm"] < 1e-5


def test_map_aligned_scores_a_rigidly_moved_map_as_the_true_one(lab_v2_run) -> None:
    """A map built from the true poses turned by 0.6 deg about the start (what SLAM's
    unobservable rotation does) scores lower than the true-pose map unaligned; moved back
    by the trajectories' alignment it scores as the true-pose map (same echoes, same
    walls, only rasterised at other cell phases)."""
    import dataclasses

    import ogm
    from eval.scores import score_objects

    ds = ogm.read_dataset(lab_v2_run.files["data"])
    true = np.asarray(ds.truth.pose)
    p = ogm.MappingParams.from_dataset(ds, model="wall")
    true_map = ogm.build_map(dataclasses.replace(ds, pose=true), p)
    rot, _ = _motion(np.radians(0.6), (0.0, 0.0))
    shift = true[0, :2] - rot @ true[0, :2]  # about the first pose
    turned = _moved(true, rot, shift)
    m = ogm.build_map(dataclasses.replace(ds, pose=turned), p)
    m = dataclasses.replace(m, slam_pose=turned, slam_backend="test")
    f1_true = score_objects(true_map, ds).scores["map"]["f1"]
    scores = score_objects(m, ds).scores
    assert scores["map"]["f1"] < f1_true - 0.1
    assert scores["trajectory"]["map_aligned"]["f1"] == pytest.approx(f1_true, abs=0.02)
    assert scores["trajectory"]["ape_aligned"]["translation"]["rmse_mm"] < 1e-3
