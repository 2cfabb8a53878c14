"""The regression gate: reference metrics with per-metric tolerances.

A baseline file (JSON, ``format = "gwogm.baseline"``) holds, for each gated metric (a
dotted path into the scores JSON, e.g. ``range.sigma_mm`` or ``map.per_feature.hole``),
its reference value, which direction is better, and how far it may move the wrong way:
``max(rel * |reference|, abs)``. A metric regresses when it moves further than that, or
when it was defined in the baseline and is now undefined (null)::

    {"format": "gwogm.baseline", "format_version": 1,
     "source": {"scenario_id": "paper-lab-plate-v1", "seed": 0, ...},
     "metrics": {"range.sigma_mm": {"value": 1.21, "better": "lower",
                                    "rel": 0.1, "abs": 0.05}, ...}}

``better`` is ``"lower"``, ``"higher"`` or ``"zero"`` (the magnitude is compared, for the
bias). The default tolerances (:data:`DEFAULT_TOLERANCES`) and why:

- sigma, RMSE may grow by 10 % (p95 by 15 %): a change the size of the paper's
  1.7 mm-vs-1.5 mm distinction, not numerical noise (the pipeline is deterministic for a
  seed, so an unchanged code gives identical numbers); a 0.05 mm floor keeps a very small
  sigma from failing on a 0.01 mm change.
- |bias| may grow by 0.3 mm (a fifth of the paper's sigma: a calibration error).
- outlier rate may grow by 0.02, miss rate by 0.05 (a few echoes in a few hundred).
- n (matched echoes) may drop by 10 %.
- precision, recall, F1, coverage, free-space accuracy may drop by 0.02 (two cells in a
  hundred); per-feature recall by 0.05 (features are short, so one gap moves it more).
- Chamfer may grow by 10 % (floor 0.2 mm), Hausdorff95 by 15 % (floor 0.5 mm).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import BaselineFormatError, EvalInputError
from .scores import read_json, write_json
from .truth import FEATURE_KINDS

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "DEFAULT_TOLERANCES",
    "Regression",
    "make_baseline",
    "write_baseline",
    "read_baseline",
    "check",
    "format_regressions",
    "parse_tolerance",
    "metric_value",
]

FORMAT = "gwogm.baseline"
FORMAT_VERSION = 1

#: metric -> (better, rel, abs); see the module docstring for the reasons.
DEFAULT_TOLERANCES: dict[str, tuple[str, float, float]] = {
    "range.n": ("higher", 0.10, 0.0),
    "range.bias_mm": ("zero", 0.0, 0.3),
    "range.sigma_mm": ("lower", 0.10, 0.05),
    "range.rmse_mm": ("lower", 0.10, 0.05),
    "range.p95_mm": ("lower", 0.15, 0.1),
    "range.outlier_rate": ("lower", 0.0, 0.02),
    "range.miss_rate": ("lower", 0.0, 0.05),
    "map.precision": ("higher", 0.0, 0.02),
    "map.recall": ("higher", 0.0, 0.02),
    "map.f1": ("higher", 0.0, 0.02),
    "map.coverage": ("higher", 0.0, 0.02),
    "map.free_accuracy": ("higher", 0.0, 0.02),
    "map.chamfer_mm": ("lower", 0.10, 0.2),
    "map.hausdorff95_mm": ("lower", 0.15, 0.5),
    **{f"map.per_feature.{k}": ("higher", 0.0, 0.05) for k in FEATURE_KINDS},
}
_BETTER = ("lower", "higher", "zero")


@dataclass(frozen=True)
class Regression:
    """One metric that moved past its tolerance."""

    metric: str
    reference: float
    current: float | None
    allowed: float

    def __str__(self) -> str:
        if self.current is None:
            return f"{self.metric}: undefined now (baseline {self.reference:.4g})"
        return (
            f"{self.metric}: {self.current:.4g} (baseline {self.reference:.4g}, "
            f"limit {self.allowed:.4g})"
        )


def metric_value(scores: dict[str, Any], metric: str) -> float | None:
    """The value at a dotted path of the scores; None when absent or null."""
    node: Any = scores
    for part in metric.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    if node is None or isinstance(node, bool) or not isinstance(node, int | float):
        return None
    v = float(node)
    return v if math.isfinite(v) else None


def parse_tolerance(text: str) -> tuple[str, float, bool]:
    """``metric=value`` -> (metric, value, relative): ``10%`` is relative (0.10), a plain
    number absolute (in the metric's unit)."""
    if "=" not in text:
        raise EvalInputError(f"{text!r}: expected metric=value, e.g. range.sigma_mm=10%")
    metric, _, value = text.partition("=")
    metric, value = metric.strip(), value.strip()
    if metric not in DEFAULT_TOLERANCES:
        raise BaselineFormatError(
            f"{text!r}: unknown metric {metric!r}; known: {', '.join(DEFAULT_TOLERANCES)}"
        )
    rel = value.endswith("%")
    try:
        v = float(value[:-1]) / 100.0 if rel else float(value)
    except ValueError:
        raise EvalInputError(
            f"{text!r}: {value!r} is not a number (or a percentage like 10%)"
        ) from None
    if not (math.isfinite(v) and v >= 0):
        raise EvalInputError(f"{text!r}: tolerance must be a non-negative number")
    return metric, v, rel


def make_baseline(
    scores: dict[str, Any], *, tolerances: dict[str, tuple[float, bool]] | None = None
) -> dict[str, Any]:
    """A baseline document from a scores document.

    Parameters
    ----------
    scores : the scores JSON (as a dict)
    tolerances : metric -> (value, relative); replaces that metric's default allowance

    Metrics undefined in ``scores`` (null) are left out: there is nothing to compare with.
    Scores that define none of the gated metrics raise :class:`BaselineFormatError`: the
    baseline would check nothing.
    """
    tolerances = tolerances or {}
    metrics: dict[str, Any] = {}
    for name, (better, rel, ab) in DEFAULT_TOLERANCES.items():
        v = metric_value(scores, name)
        if v is None:
            continue
        if name in tolerances:
            t, is_rel = tolerances[name]
            rel, ab = (t, 0.0) if is_rel else (0.0, t)
        metrics[name] = {"value": v, "better": better, "rel": rel, "abs": ab}
    if not metrics:
        raise BaselineFormatError(
            "the scores define none of the gated metrics; a baseline of them would check nothing"
        )
    inputs = scores.get("inputs", {}) if isinstance(scores, dict) else {}
    source = {k: inputs.get(k) for k in ("scenario_id", "seed", "software", "dataset_sha256")}
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "source": source,
        "metrics": metrics,
    }


def write_baseline(
    scores: dict[str, Any],
    path: str | os.PathLike[str],
    *,
    tolerances: dict[str, tuple[float, bool]] | None = None,
) -> Path:
    """Write :func:`make_baseline` of ``scores`` to ``path`` (atomically)."""
    return write_json(make_baseline(scores, tolerances=tolerances), path)


def read_baseline(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read and validate a baseline file."""
    doc = read_json(path, what="baseline")
    _validate(doc, str(path))
    return doc


def _validate(doc: Any, src: str) -> None:
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise BaselineFormatError(f"{src}: not a gwogm baseline (format is not {FORMAT!r})")
    if doc.get("format_version") != FORMAT_VERSION:
        raise BaselineFormatError(
            f"{src}: baseline format_version {doc.get('format_version')!r}; "
            f"this gate reads {FORMAT_VERSION}"
        )
    metrics = doc.get("metrics")
    if not isinstance(metrics, dict):
        raise BaselineFormatError(f"{src}: baseline has no 'metrics' table")
    for name, m in metrics.items():
        if not isinstance(m, dict) or not {"value", "better", "rel", "abs"} <= set(m):
            raise BaselineFormatError(f"{src}: metric {name!r} needs value, better, rel and abs")
        if m["better"] not in _BETTER:
            raise BaselineFormatError(
                f"{src}: metric {name!r}: better is {m['better']!r}; expected one of {_BETTER}"
            )
        for key in ("value", "rel", "abs"):
            if not _is_finite_number(m[key]) or (key != "value" and m[key] < 0):
                need = "a finite number" if key == "value" else "a finite number >= 0"
                raise BaselineFormatError(
                    f"{src}: metric {name!r}: {key} is {m[key]!r}; expected {need}"
                )
    if not metrics:
        raise BaselineFormatError(f"{src}: baseline gates no metric; it would check nothing")


def _is_finite_number(v: Any) -> bool:
    """An int or float (not a bool, a string, a list or null) that is finite."""
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def check(scores: dict[str, Any], baseline: dict[str, Any]) -> list[Regression]:
    """Every metric of ``baseline`` that ``scores`` regressed on (empty list = pass)."""
    _validate(baseline, "baseline")
    out: list[Regression] = []
    for name, m in baseline["metrics"].items():
        ref = m["value"]
        if ref is None:
            continue
        ref = float(ref)
        allowance = max(float(m["rel"]) * abs(ref), float(m["abs"]))
        cur = metric_value(scores, name)
        better = m["better"]
        if better == "lower":
            allowed = ref + allowance
            bad = cur is None or cur > allowed + 1e-12
        elif better == "higher":
            allowed = ref - allowance
            bad = cur is None or cur < allowed - 1e-12
        else:
            allowed = abs(ref) + allowance
            bad = cur is None or abs(cur) > allowed + 1e-12
        if bad:
            out.append(Regression(name, ref, cur, allowed))
    return out


def format_regressions(regressions: list[Regression]) -> str:
    """One line per regressed metric."""
    return "\n".join(f"regressed: {r}" for r in regressions)
