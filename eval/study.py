"""Parameter studies: a grid of one-command runs, one row of scores per grid point.

The grid is generic over dotted scenario keys (``{"robot.arrangements_deg": [[0, 90],
[0, 45, 90]], "noise.snr_db": [20, 30]}``); the CLI's ``--arrangements``, ``--snr-db``,
``--step`` and ``--vary KEY=[...]`` fill it. Each grid point gets its own seed, derived
from the base seed and the point's parameters (not its position in the grid or the worker
that runs it), so the results are identical for any ``workers`` and adding a value to an
axis leaves the other points' numbers unchanged.

Outputs in the study folder: ``points/<slug>/`` (data, map, scores of each point),
``study.csv``, ``study.json`` and ``study_<key>.png`` (F1, coverage and sigma against each
varied key; one marker per point, the line through the mean over the other keys; drawn by
:func:`eval.plots.plot_study`).
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gwcore.atomic import atomic_path

from .errors import EvalInputError
from .scores import write_json

__all__ = [
    "METRICS",
    "StudyResult",
    "axes_from_cli",
    "grid_points",
    "point_seed",
    "study",
]

#: Columns of ``study.csv`` taken from each point's scores (dotted paths).
METRICS = (
    "map.f1",
    "map.precision",
    "map.recall",
    "map.coverage",
    "map.free_accuracy",
    "map.chamfer_mm",
    "range.n",
    "range.sigma_mm",
    "range.bias_mm",
    "range.outlier_rate",
    "range.miss_rate",
    "map.per_feature.outer",
    "map.per_feature.hole",
    "map.per_feature.cut",
    "map.per_feature.weld",
    "pose.final_drift_m",
    "pose.rms_drift_m",
)


def _parse_list(text: str, what: str) -> list[float]:
    try:
        vals = [float(v) for v in text.replace(" ", "").split(",") if v]
    except ValueError:
        raise EvalInputError(f"{what} {text!r}: expected comma-separated numbers") from None
    if not vals:
        raise EvalInputError(f"{what} {text!r}: no values")
    return vals


def axes_from_cli(
    *,
    arrangements: Sequence[str] = (),
    snr_db: Sequence[float] = (),
    step: Sequence[float] = (),
    vary: Sequence[str] = (),
) -> dict[str, list[Any]]:
    """The grid axes of the study command line, as dotted scenario keys -> values.

    ``vary`` items are ``KEY=[V1, V2, ...]`` with a TOML array of values.
    """
    axes: dict[str, list[Any]] = {}
    if arrangements:
        axes["robot.arrangements_deg"] = [_parse_list(a, "--arrangements") for a in arrangements]
    if snr_db:
        axes["noise.snr_db"] = [float(v) for v in snr_db]
    if step:
        axes["robot.step"] = [float(v) for v in step]
    for item in vary:
        key, sep, value = item.partition("=")
        key = key.strip()
        try:
            vals = tomllib.loads(f"v = {value.strip()}")["v"] if sep else None
        except tomllib.TOMLDecodeError:
            vals = None
        if not key or not isinstance(vals, list) or not vals:
            raise EvalInputError(
                f"--vary {item!r}: expected KEY=[V1, V2, ...] (a TOML array), "
                "e.g. mapping.threshold_db=[-26, -20]"
            )
        if key in axes:
            raise EvalInputError(f"--vary {key}: this key is already varied")
        axes[key] = vals
    if not axes:
        raise EvalInputError(
            "nothing to vary: give --arrangements, --snr-db, --step or --vary KEY=[...]"
        )
    return axes


def grid_points(axes: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """Cartesian product of the axes, in a stable order (last key fastest)."""
    keys = list(axes)
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*axes.values())]


def _canonical(point: Mapping[str, Any]) -> str:
    return json.dumps({k: point[k] for k in sorted(point)}, sort_keys=True)


def point_seed(base_seed: int, point: Mapping[str, Any]) -> int:
    """Seed of one grid point: from ``SeedSequence`` of the base seed and a hash of the
    point's parameters, so it depends on neither the worker nor the grid order."""
    digest = hashlib.sha256(_canonical(point).encode()).digest()
    words = [int.from_bytes(digest[i : i + 4], "little") for i in range(0, 16, 4)]
    ss = np.random.SeedSequence([int(base_seed), *words])
    return int(ss.generate_state(1, dtype=np.uint32)[0] & 0x7FFFFFFF)


def _label(value: Any) -> str:
    if isinstance(value, list | tuple):
        return ",".join(_label(v) for v in value)
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def _slug(point: Mapping[str, Any]) -> str:
    parts = [f"{k.split('.')[-1]}={_label(v)}" for k, v in point.items()]
    return re.sub(r"[^A-Za-z0-9=,._-]+", "_", "__".join(parts))


def _get(scores: Mapping[str, Any], dotted: str) -> Any:
    node: Any = scores
    for p in dotted.split("."):
        if not isinstance(node, Mapping) or p not in node:
            return None
        node = node[p]
    return node


def _run_point(job: tuple[str, str, int, dict[str, Any], dict[str, Any]]) -> dict[str, Any]:
    from .run import run

    scenario, outdir, seed, base_overrides, point = job
    res = run(
        scenario,
        outdir,
        seed=seed,
        overrides={**base_overrides, **point},
        workers=1,
        progress=False,
        plots=False,
        report=False,
    )
    row: dict[str, Any] = {k: _label(v) for k, v in point.items()}
    row["seed"] = seed
    row["dir"] = os.path.relpath(outdir, Path(outdir).parent.parent)
    for m in METRICS:
        row[m] = _get(res.scores, m)
    return row


@dataclass(frozen=True)
class StudyResult:
    """Rows (one per grid point: parameters, seed, metrics) and the files written."""

    axes: dict[str, list[Any]]
    rows: list[dict[str, Any]]
    files: dict[str, Path]

    def labels(self, key: str) -> list[str]:
        """The values of axis ``key`` as the rows label them."""
        return [_label(v) for v in self.axes[key]]

    def table_text(self) -> str:
        """The rows as an aligned text table of the parameters, F1, coverage and sigma."""
        cols = [*self.axes, "map.f1", "map.coverage", "range.sigma_mm", "range.bias_mm"]
        head = [c.split(".")[-1] for c in cols]

        def cell(v: Any) -> str:
            if v is None:
                return "n/a"
            return f"{v:.3f}" if isinstance(v, float) else str(v)

        body = [[cell(r[c]) for c in cols] for r in self.rows]
        widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(head)]
        lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
        lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)) for b in body]
        return "\n".join(lines)


def study(
    scenario: str | os.PathLike[str],
    outdir: str | os.PathLike[str],
    *,
    axes: Mapping[str, Sequence[Any]],
    seed: int = 0,
    overrides: Mapping[str, Any] | None = None,
    workers: int | None = None,
    plots: bool = True,
    executor: str = "process",
    scheduler: str | None = None,
) -> StudyResult:
    """Run every grid point of ``axes`` on ``scenario`` and tabulate the scores.

    Parameters
    ----------
    scenario : built-in id or TOML path
    outdir : study folder
    axes : dotted scenario key -> list of values
    seed : base seed; each point's seed is :func:`point_seed` of it
    overrides : fixed ``--set`` overrides applied to every point (the axes win)
    workers : grid points run in parallel (None = all cores, 1 = in this process)
    plots : write ``study_<key>.png``
    executor : "process" (a local pool) or "dask" (dask.distributed, extra ``[dask]``)
    scheduler : dask scheduler address; without one a LocalCluster of ``workers`` starts
    """
    import scenarios

    if executor not in ("process", "dask"):
        raise EvalInputError(f"executor must be 'process' or 'dask' (got {executor!r})")
    if seed < 0:
        raise EvalInputError(f"seed must be a non-negative integer (got {seed})")
    grid_axes: dict[str, list[Any]] = {k: list(v) for k, v in axes.items()}
    points = grid_points(grid_axes)
    base = dict(overrides or {})
    for p in points:  # fail fast on a bad key or value, before any simulation
        scenarios.load(str(scenario), {**base, **p})
    out = Path(outdir)
    (out / "points").mkdir(parents=True, exist_ok=True)
    jobs = [
        (str(scenario), str(out / "points" / _slug(p)), point_seed(seed, p), base, p)
        for p in points
    ]
    n = workers if workers is not None else (os.cpu_count() or 1)
    if executor == "dask":
        from gwsim.executors import dask_map  # same seeds per point: identical rows

        rows = list(dask_map(_run_point, jobs, workers=n, scheduler=scheduler))
    elif n <= 1 or len(jobs) == 1:
        rows = [_run_point(j) for j in jobs]
    else:
        import multiprocessing

        # spawn, not fork: the mapping kernels may have started OpenMP threads already
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=min(n, len(jobs)), mp_context=ctx) as pool:
            rows = list(pool.map(_run_point, jobs))
    files = {"csv": out / "study.csv", "json": out / "study.json"}
    keys = list(rows[0]) if rows else []
    with (
        atomic_path(files["csv"], suffix=".tmp") as tmp,
        open(tmp, "w", newline="", encoding="utf-8") as fh,
    ):
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: "" if r[k] is None else r[k] for k in keys})
    write_json(
        {"scenario": str(scenario), "base_seed": seed, "overrides": base, "axes": grid_axes,
         "rows": rows},
        files["json"],
    )  # fmt: skip
    result = StudyResult(axes=grid_axes, rows=rows, files=files)
    if plots:
        from .plots import plot_study

        files.update(plot_study(result, out))
    return result
