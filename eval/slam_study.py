"""Odometry-only, SLAM and true-pose mapping side by side (docs/slam.md, "Figures").

For each dataset (simulated, with ``truth/pose``) it builds three maps of the same echoes:
from the believed poses (``gwogm map``), from the SLAM poses (``gwogm slam``) and from the
true poses (the best any pose estimate could do: ``truth/pose`` put in place of ``pose``;
only evaluation may read it), scores each against the true geometry and reports evo's
trajectory errors and the SLAM step's time::

    python -m eval.slam_study runs/v3-s*.h5 -o runs/slam-study

(``--slam-param NAME=VALUE`` sets a :class:`gwslam.SlamParams` field, ``--backend``
the estimator, ``gtsam`` or ``pf``) writes
``study.json`` (one record per dataset), ``study.md`` (the table and the medians
per scenario) and, per dataset, ``NAME-trajectories.png`` and ``NAME-error.png``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from .scores import score_objects, to_jsonable
from .trajectory_scores import trajectory_errors

__all__ = ["study_one", "summarise", "main"]


def study_one(
    path: str | Path, plots: Path | None = None, slam_params: Any = None,
    backend: str = "gtsam",
) -> dict[str, Any]:  # fmt: skip
    """The record of one dataset (module docstring); ``slam_params`` a
    :class:`gwslam.SlamParams` (default its defaults), ``backend`` one of
    ``gwslam.BACKENDS``."""
    import gwslam
    import ogm

    ds = ogm.read_dataset(path)
    if ds.truth is None or ds.truth.pose is None:
        true = np.asarray(ds.pose)  # no drift: the believed poses are the true ones
    else:
        true = np.asarray(ds.truth.pose)
    p = ogm.MappingParams.from_dataset(ds, model="wall")
    odo_map = ogm.build_map(ds, p)
    t0 = time.perf_counter()
    slam_map, res = gwslam.slam_map(ds, p, slam_params, backend=backend)
    seconds = time.perf_counter() - t0
    at_truth = dataclasses.replace(ds, pose=true)
    true_map = ogm.build_map(at_truth, p)
    f1: dict[str, Any] = {}
    for name, m in (("odometry", odo_map), ("slam", slam_map), ("true_pose", true_map)):
        scores = score_objects(m, ds).scores
        f1[name] = scores["map"]["f1"]
        if name == "slam":  # None without truth/pose (no drift: nothing to align)
            f1["slam_aligned"] = scores.get("trajectory", {}).get("map_aligned", {}).get("f1")
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(ds.pose[:, :2], axis=0).T))])
    moved = np.hypot(*(res.poses[:, :2] - np.asarray(ds.pose)[:, :2]).T)
    record = {
        "dataset": str(path),
        "scenario_id": ds.attrs.get("scenario_id"),
        "seed": ds.attrs.get("seed"),
        "path_m": float(travelled[-1]),
        "n_poses": int(len(ds.pose)),
        "backend": backend,
        "slam_seconds": seconds,
        "f1": f1,
        "slam": trajectory_errors(true, res.poses),
        "odometry": trajectory_errors(true, ds.pose),
        "moved_max_mm": float(moved.max() * 1e3),
        "moved_rms_mm": float(np.sqrt(np.mean(moved**2)) * 1e3),
        "heading_rate_deg_per_m": float(np.degrees(res.heading_rate)),
        "scale": res.scale,
        "heading_sigma_max_deg": float(np.degrees(res.pose_sigma[:, 2].max())),
        "position_sigma_max_mm": float(res.pose_sigma[:, :2].max() * 1e3),
        "noise": {
            "odometry_translation": res.odometry_translation,
            "odometry_heading_deg": res.odometry_heading_deg,
            "range_sigma": res.range_sigma,
        },
    }
    if plots is not None:
        from .plots import slam_error_figure, slam_trajectory_figure

        stem = Path(path).stem
        slam_trajectory_figure(
            slam_map, true, ds.pose, res.poses, ds, plots / f"{stem}-trajectories.png"
        )
        slam_error_figure(travelled, true, ds.pose, res.poses, res.pose_sigma,
                          plots / f"{stem}-error.png")  # fmt: skip
    return to_jsonable(record)


def _median(rows: list[dict[str, Any]], get: Any) -> float:
    vals = [get(r) for r in rows]
    vals = [v for v in vals if v is not None]
    return float(np.median(vals)) if vals else float("nan")


def _f1_cell(v: float) -> str:
    """An F1 for the table; ``n/a`` where there is none (no ``truth/pose`` to align to)."""
    return f"{v:.3f}" if np.isfinite(v) else "n/a"


def _ratio(record: dict[str, Any], which: str) -> float:
    """Odometry's translation RMSE over SLAM's, ``which`` = ``ape`` or ``ape_aligned``."""
    odo = record["odometry"][which]["translation"]["rmse_mm"]
    return float(odo / max(record["slam"][which]["translation"]["rmse_mm"], 1e-12))


def summarise(records: list[dict[str, Any]]) -> str:
    """The markdown table: one row per dataset, then the medians per scenario."""
    head = (
        "| dataset | path m | APE RMSE odometry mm | APE RMSE SLAM mm | ratio | SLAM aligned mm "
        "| ratio aligned | heading RMSE odo / SLAM deg | F1 odometry | F1 SLAM | F1 SLAM aligned "
        "| F1 true pose | SLAM s |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    )

    def row(name: str, rs: list[dict[str, Any]]) -> str:
        o = _median(rs, lambda r: r["odometry"]["ape"]["translation"]["rmse_mm"])
        s = _median(rs, lambda r: r["slam"]["ape"]["translation"]["rmse_mm"])
        a = _median(rs, lambda r: r["slam"]["ape_aligned"]["translation"]["rmse_mm"])
        ho = _median(rs, lambda r: r["odometry"]["ape"]["heading"]["rmse_deg"])
        hs = _median(rs, lambda r: r["slam"]["ape"]["heading"]["rmse_deg"])
        ratio = _median(rs, lambda r: _ratio(r, "ape"))
        ratio_a = _median(rs, lambda r: _ratio(r, "ape_aligned"))
        return (
            f"| {name} | {_median(rs, lambda r: r['path_m']):.1f} | {o:.2f} | {s:.2f} | "
            f"{ratio:.1f} | {a:.2f} | {ratio_a:.1f} | {ho:.2f} / {hs:.2f} | "
            f"{_median(rs, lambda r: r['f1']['odometry']):.3f} | "
            f"{_median(rs, lambda r: r['f1']['slam']):.3f} | "
            f"{_f1_cell(_median(rs, lambda r: r['f1'].get('slam_aligned')))} | "
            f"{_median(rs, lambda r: r['f1']['true_pose']):.3f} | "
            f"{_median(rs, lambda r: r['slam_seconds']):.1f} |\n"
        )

    body = "".join(row(Path(r["dataset"]).stem, [r]) for r in records)
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault(str(r["scenario_id"]), []).append(r)
    med = "".join(row(f"**median {k}** ({len(v)})", v) for k, v in groups.items())
    return head + body + med


def _slam_param(arg: str) -> tuple[str, Any]:
    """``NAME=VALUE`` as a :class:`gwslam.SlamParams` field: a number, ``true`` /
    ``false`` for a bool field, the text for a str field."""
    import gwslam

    name, _, text = arg.partition("=")
    fields = {f.name: f for f in dataclasses.fields(gwslam.SlamParams)}
    if name not in fields:
        raise SystemExit(f"--slam-param {arg!r}: no SlamParams field {name!r}")
    kind = str(fields[name].type)
    if kind == "bool":
        if text.lower() not in ("true", "false"):
            raise SystemExit(f"--slam-param {arg!r}: {name} takes true or false")
        return name, text.lower() == "true"
    if kind == "str":
        return name, text
    if kind == "int":
        return name, int(text)
    return name, float(text)


def main(argv: list[str] | None = None) -> int:
    import gwslam

    ap = argparse.ArgumentParser(prog="python -m eval.slam_study", description=__doc__)
    ap.add_argument("datasets", nargs="+", metavar="DATA.h5")
    ap.add_argument("-o", "--output", required=True, metavar="DIR")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument(
        "--slam-param", action="append", default=[], metavar="NAME=VALUE",
        help="a gwslam.SlamParams field (a number, true/false or a word), e.g. "
        "odometry_heading_deg=0.1 or noise=fixed",
    )  # fmt: skip
    ap.add_argument("--backend", choices=gwslam.BACKENDS, default="gtsam")
    args = ap.parse_args(argv)
    given = dict(_slam_param(a) for a in args.slam_param)
    sp = gwslam.SlamParams(**given)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    records = []
    for d in args.datasets:
        records.append(study_one(d, None if args.no_plots else out, sp, args.backend))
        print(f"{d}: done", flush=True)
    (out / "study.json").write_text(json.dumps(records, indent=1) + "\n", encoding="utf-8")
    table = summarise(records)
    (out / "study.md").write_text(table, encoding="utf-8")
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
