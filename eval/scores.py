"""Score a map file against its dataset's truth and write the scores JSON.

The JSON (docs/evaluation.md; the keys are a contract)::

    {"range": {"n", "bias_mm", "sigma_mm", "rmse_mm", "p95_mm", "outlier_rate",
               "miss_rate", "histogram": {"edges_mm", "counts"}},
     "map": {"precision", "recall", "f1", "chamfer_mm", "hausdorff95_mm", "coverage",
             "free_accuracy", "per_feature": {"outer", "hole", "cut", "weld"}},
     "inputs": {...},
     "range_breakdown": {"arrangement": {...}, "kind": {...}},
     "histogram_fine": {"edges_mm", "counts"},
     "pose": {"final_drift_m", "rms_drift_m", "max_drift_m", "final_heading_drift_deg"},
     "trajectory": {"ape", "ape_aligned", "rpe", "odometry", "map_aligned", ...}}

``pose`` (eval.pose_scores) is present only when the dataset has a ``truth/pose``;
``trajectory`` (eval.trajectory_scores, evo's APE and RPE) only when, besides, the map
carries corrected poses (``slam/pose``, ``gwogm slam``); its ``map_aligned`` is the
``map`` section against the truth moved into the SLAM frame by evo's alignment of the
trajectories (eval.trajectory_scores).

NaN (undefined, e.g. sigma of fewer than two errors) is written as ``null``.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gwcore.atomic import atomic_path
from gwcore.hashing import sha256_file

from .defaults import DEFAULTS
from .errors import DatasetMismatchError, EvalInputError
from .map_scores import map_scores
from .pose_scores import pose_drift
from .range_error import RangeResult, evaluate_ranges
from .truth import TrueGeometry, truth_from_dataset
from .wall_scores import wall_scores

__all__ = [
    "RANGE_KEYS",
    "MAP_KEYS",
    "HISTOGRAM_KEYS",
    "Scored",
    "score_file",
    "score_objects",
    "resolve_dataset",
    "to_jsonable",
    "write_json",
    "read_json",
]

#: Keys of the ``range`` section, in order (contract).
RANGE_KEYS = (
    "n",
    "bias_mm",
    "sigma_mm",
    "rmse_mm",
    "p95_mm",
    "outlier_rate",
    "miss_rate",
    "histogram",
)
#: Keys of the ``map`` section, in order (contract).
MAP_KEYS = (
    "precision",
    "recall",
    "f1",
    "chamfer_mm",
    "hausdorff95_mm",
    "coverage",
    "free_accuracy",
    "per_feature",
)
HISTOGRAM_KEYS = ("edges_mm", "counts")


@dataclass(frozen=True)
class Scored:
    """Scores plus what plots and reports need.

    Attributes
    ----------
    scores : dict, the JSON document
    truth : TrueGeometry
    range : RangeResult
    omap : the ``ogm.OccupancyMap`` scored (or any object with ``log_odds``, ``grid``)
    """

    scores: dict[str, Any]
    truth: TrueGeometry
    range: RangeResult
    omap: Any


def resolve_dataset(map_path: str | os.PathLike[str], omap: Any, override: Any = None) -> Path:
    """The dataset a map was made from, checked against the map's ``source_sha256``.

    ``source_dataset`` is tried as written and, when relative, also relative to the map's
    folder. ``override`` (a path) replaces the recorded location but is still checked.

    Raises
    ------
    DatasetMismatchError
        The dataset is missing or its sha256 differs from the one the map recorded.
    """
    recorded = str(getattr(omap, "source_dataset", "") or "")
    if override is not None:
        candidates = [Path(override)]
    else:
        if not recorded:
            raise DatasetMismatchError(
                f"{map_path}: map records no source_dataset to score against"
            )
        candidates = [Path(recorded)]
        if not Path(recorded).is_absolute():
            candidates.append(Path(map_path).resolve().parent / recorded)
    path = next((c for c in candidates if c.is_file()), None)
    if path is None:
        raise DatasetMismatchError(
            f"{map_path}: source dataset {candidates[0]} not found "
            "(move it back or pass --dataset PATH)"
        )
    want = str(getattr(omap, "source_sha256", "") or "")
    if want:
        got = sha256_file(path)
        if got != want:
            raise DatasetMismatchError(
                f"{map_path}: dataset {path} has changed since the map was made "
                f"(sha256 {got[:12]}... != recorded {want[:12]}...); re-run gwogm map"
            )
    return path


def _mapping_setting(omap: Any, ds: Any, key: str, default: Any) -> Any:
    params = getattr(omap, "params", None) or {}
    if key in params:
        return params[key]
    if hasattr(ds, "scenario_section"):
        return ds.scenario_section("mapping").get(key, default)
    return default


def score_objects(
    omap: Any,
    ds: Any,
    *,
    truth: TrueGeometry | None = None,
    tolerance: float = DEFAULTS.map_tolerance,
    gate: float = DEFAULTS.range_gate,
    occupied_p: float = DEFAULTS.occupied_p,
    free_p: float = DEFAULTS.free_p,
    inputs: dict[str, Any] | None = None,
) -> Scored:
    """Score an in-memory map against an in-memory dataset.

    Parameters
    ----------
    omap : ``ogm.OccupancyMap`` (``log_odds``, ``grid``, ``echoes``, ``params``)
    ds : ``ogm.Dataset`` (``pose``, ``arrangement``, ``generator_offset``, ``attrs``,
        ``truth``)
    truth : TrueGeometry, optional; by default from ``ds``
    tolerance, gate : float, m
    occupied_p, free_p : float
    inputs : dict, extra entries for the ``inputs`` section (paths, hashes)
    """
    truth = truth if truth is not None else truth_from_dataset(ds)
    beta = float(ds.attrs["beta"])
    z_max = float(_mapping_setting(omap, ds, "z_max", DEFAULTS.z_max))
    k = int(_mapping_setting(omap, ds, "echoes_per_direction", DEFAULTS.echoes_per_direction))
    true_pose = ds.truth.pose if getattr(ds, "truth", None) is not None else None
    echoes = omap.echoes.columns() if hasattr(omap.echoes, "columns") else omap.echoes
    rr = evaluate_ranges(
        truth,
        echoes,
        pose=ds.pose,
        arrangement=ds.arrangement,
        generator_offset=ds.generator_offset,
        beta=beta,
        true_pose=true_pose,
        gate=gate,
        z_max=z_max,
        echoes_per_direction=k,
    )
    ms = map_scores(
        truth, omap.log_odds, omap.grid, tolerance=tolerance, occupied_p=occupied_p, free_p=free_p
    )
    grid = omap.grid
    info: dict[str, Any] = {
        "scenario_id": ds.attrs.get("scenario_id"),
        "seed": ds.attrs.get("seed"),
        "software": ds.attrs.get("software"),
        "beta_deg": math.degrees(beta),
        "group_velocity": float(ds.attrs["group_velocity"]),
        "grid_resolution_m": float(grid.resolution),
        "grid_shape": [int(v) for v in np.asarray(omap.log_odds).shape],
        "map_tolerance_mm": tolerance * 1e3,
        "range_gate_mm": gate * 1e3,
        "occupied_p": occupied_p,
        "free_p": free_p,
        "z_max_m": z_max,
        "echoes_per_direction": k,
        "true_pose_used": true_pose is not None,
        "n_poses": int(np.asarray(ds.pose).shape[0]),
        "arrangements_deg": [float(v) for v in np.degrees(np.asarray(ds.arrangement))],
        "mapping_params": dict(getattr(omap, "params", None) or {}),
    }
    info.update(inputs or {})
    scores = {
        "range": rr.summary(),
        "map": ms,
        "inputs": info,
        "range_breakdown": rr.breakdown(),
        "histogram_fine": rr.fine_histogram(),
    }
    if true_pose is not None:
        scores["pose"] = pose_drift(true_pose, ds.pose)
        slam_pose = getattr(omap, "slam_pose", None)
        if slam_pose is not None:
            from .trajectory_scores import rigid_alignment, trajectory_scores

            block = trajectory_scores(
                true_pose, slam_pose, ds.pose, backend=getattr(omap, "slam_backend", "")
            )
            rot, shift = rigid_alignment(true_pose, slam_pose)
            block["map_aligned"] = map_scores(
                truth.moved(rot.T, -rot.T @ shift), omap.log_odds, omap.grid,
                tolerance=tolerance, occupied_p=occupied_p, free_p=free_p,
            )  # fmt: skip
            scores["trajectory"] = block
    walls = getattr(omap, "walls", None)
    if walls is not None:
        scores["walls"] = wall_scores(walls.segments, truth, tolerance=tolerance)
    return Scored(scores=to_jsonable(scores), truth=truth, range=rr, omap=omap)


def score_file(
    map_path: str | os.PathLike[str],
    *,
    dataset: str | os.PathLike[str] | None = None,
    tolerance: float = DEFAULTS.map_tolerance,
    gate: float = DEFAULTS.range_gate,
) -> Scored:
    """Read a map and the dataset it was made from, check the dataset and score.

    Raises
    ------
    DatasetMismatchError
        The dataset is missing or changed (see :func:`resolve_dataset`).
    """
    import ogm

    if not Path(map_path).is_file():
        raise EvalInputError(f"{map_path}: no such map file")
    omap = ogm.read_map(map_path)
    ds_path = resolve_dataset(map_path, omap, dataset)
    ds = ogm.read_dataset(ds_path)
    inputs = {
        "map": str(map_path),
        "map_sha256": sha256_file(map_path),
        "dataset": str(ds_path),
        "dataset_sha256": str(getattr(omap, "source_sha256", "") or sha256_file(ds_path)),
    }
    return score_objects(omap, ds, tolerance=tolerance, gate=gate, inputs=inputs)


def to_jsonable(obj: Any) -> Any:
    """Plain JSON types: NaN/inf -> None, numpy scalars and arrays -> Python."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, bool | int | str) or obj is None:
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return str(obj)


def write_json(doc: Any, path: str | os.PathLike[str]) -> Path:
    """Write ``doc`` as indented JSON atomically (temporary file in the folder, rename)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(to_jsonable(doc), indent=2, allow_nan=False) + "\n"
    with atomic_path(p, suffix=".tmp") as tmp:
        Path(tmp).write_text(text, encoding="utf-8")
    return p


def read_json(path: str | os.PathLike[str], *, what: str = "JSON") -> Any:
    """Read a JSON file; a missing or malformed one raises :class:`EvalInputError`."""
    p = Path(path)
    if not p.is_file():
        raise EvalInputError(f"{p}: no such {what} file")
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as e:
        raise EvalInputError(f"{p}: not valid JSON ({e.msg} at line {e.lineno})") from None


def headline(scores: dict[str, Any]) -> str:
    """A few lines with the numbers people look at first (mm, fractions)."""

    def f(v: Any, fmt: str) -> str:
        return "n/a" if v is None else format(v, fmt)

    r, m = scores["range"], scores["map"]
    pf = m.get("per_feature", {})
    feats = ", ".join(f"{k} {f(v, '.2f')}" for k, v in pf.items() if v is not None)
    lines = []
    tr = scores.get("trajectory")
    if tr is not None:
        a, o = tr["ape"]["translation"], tr["odometry"]["ape"]["translation"]
        lines.append(
            f"trajectory: APE RMSE {f(a['rmse_mm'], '.2f')} mm (odometry "
            f"{f(o['rmse_mm'], '.2f')} mm), aligned "
            f"{f(tr['ape_aligned']['translation']['rmse_mm'], '.2f')} mm, heading RMSE "
            f"{f(tr['ape']['heading']['rmse_deg'], '.2f')} deg"
        )
        if "map_aligned" in tr:
            lines.append(f"map F1 after that alignment: {f(tr['map_aligned']['f1'], '.3f')}")
    return "\n".join(
        [
            f"range: n {r['n']}, sigma {f(r['sigma_mm'], '.2f')} mm (paper: < 1.7 mm), "
            f"bias {f(r['bias_mm'], '+.2f')} mm, p95 {f(r['p95_mm'], '.2f')} mm, "
            f"outliers {f(r['outlier_rate'], '.1%')}, misses {f(r['miss_rate'], '.1%')}",
            f"map:   F1 {f(m['f1'], '.3f')} (precision {f(m['precision'], '.3f')}, "
            f"recall {f(m['recall'], '.3f')}), coverage {f(m['coverage'], '.3f')}, "
            f"Chamfer {f(m['chamfer_mm'], '.2f')} mm, HD95 {f(m['hausdorff95_mm'], '.1f')} mm",
            f"recall per feature: {feats or 'n/a'}",
            *lines,
        ]
    )
