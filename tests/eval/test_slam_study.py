"""The table of ``eval.slam_study``: medians of per-dataset ratios, not ratios of medians.

The truth is arithmetic done by hand on three made-up records.
"""

from __future__ import annotations

from typing import Any

from eval.slam_study import summarise


def _record(seed: int, odo: float, slam: float, odo_a: float, slam_a: float) -> dict[str, Any]:
    def errs(mm: float, mm_a: float) -> dict[str, Any]:
        return {
            "ape": {"translation": {"rmse_mm": mm}, "heading": {"rmse_deg": 0.5}},
            "ape_aligned": {"translation": {"rmse_mm": mm_a}},
        }

    return {
        "dataset": f"runs/plate-s{seed}.h5",
        "scenario_id": "plate",
        "seed": seed,
        "path_m": 3.4,
        "slam_seconds": 2.0,
        "f1": {"odometry": 0.3, "slam": 0.7, "slam_aligned": 0.9 + 0.01 * seed, "true_pose": 0.95},
        "odometry": errs(odo, odo_a),
        "slam": errs(slam, slam_a),
    }


def _last_row(lines: list[str]) -> dict[str, str]:
    """The table's last row (the medians), by column name."""
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    return dict(zip(header, (c.strip() for c in lines[-1].strip("|").split("|")), strict=True))


def test_median_row_takes_medians_of_the_per_dataset_ratios() -> None:
    records = [
        _record(0, 20.0, 10.0, 10.0, 1.0),  # ratio 2, aligned 10
        _record(1, 30.0, 3.0, 12.0, 3.0),  # ratio 10, aligned 4
        _record(2, 40.0, 4.0, 8.0, 1.0),  # ratio 10, aligned 8
    ]
    lines = summarise(records).strip().splitlines()
    median = _last_row(lines)
    assert median["dataset"] == "**median plate** (3)"
    assert median["ratio"] == "10.0"  # median of 2, 10, 10 (ratio of the medians: 30 / 4)
    assert median["ratio aligned"] == "8.0"  # median of 10, 4, 8 (of the medians: 10 / 1)
    assert median["SLAM aligned mm"] == "1.00"
    assert median["F1 SLAM aligned"] == "0.910"
    assert len(lines) == 2 + 3 + 1


def test_aligned_f1_is_na_without_true_poses() -> None:
    r = _record(0, 0.0, 0.7, 0.0, 0.4)
    r["f1"]["slam_aligned"] = None  # a dataset without truth/pose
    median = _last_row(summarise([r]).strip().splitlines())
    assert median["F1 SLAM aligned"] == "n/a"
    assert median["F1 SLAM"] == "0.700"
