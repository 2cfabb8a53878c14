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
