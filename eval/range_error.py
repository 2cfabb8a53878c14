"""Range errors of detected echoes against the true specular reflectors (docs/evaluation.md).

Each echo was ranged along a beam: generator position ``(x, y)`` (m, world), beam
direction ``theta`` (rad, world) and half-angle ``beta`` (rad). A true reflector segment
is a *specular candidate* of that beam when

1. the foot of the perpendicular from the generator onto the segment's line lies within
   the segment (the first-order image of the generator exists),
2. the direction generator -> foot is within ``beta`` of ``theta`` (the segment's normal
   toward the generator points back along the beam), and
3. the line of sight generator -> foot stays inside the plate (when the plate polygon is
   known; welds are internal lines that a wave crosses, so they do not block it).

The candidate's true range is the perpendicular distance. An echo is matched to the
candidate whose true range is nearest to the measured one, if that is within the gate
(:attr:`eval.defaults.EvalDefaults.range_gate`); otherwise it is an outlier. The error is
measured - true. A candidate among the ``echoes_per_direction`` nearest of a beam, within
``z_max``, that no echo of that beam was matched to, is a miss.

The geometry used is the *true* one: when the dataset records a true pose (odometry
drift), beams are placed at the true pose, since that is where the waves travelled.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gwcore.frames import beam_angles, sensor_to_world, wrap_angle

from .defaults import DEFAULTS
from .errors import EvalInputError
from .truth import FEATURE_KINDS, TrueGeometry

__all__ = [
    "Beams",
    "RangeMatch",
    "RangeResult",
    "beams_from_poses",
    "specular_candidates",
    "match_echoes",
    "miss_counts",
    "range_statistics",
    "error_histogram",
    "fine_histogram",
    "evaluate_ranges",
]

_SAME = 1e-6  # m: two candidate ranges closer than this are the same reflection


@dataclass(frozen=True)
class Beams:
    """Every beam of a dataset: one per (pose, arrangement, direction).

    Attributes
    ----------
    x, y : (P, A, 2) float64, m
        Generator world position.
    theta : (P, A, 2) float64, rad
        Beam world direction; index 0 of the last axis is forward (+1), 1 backward (-1).
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]

    def index(self, pose: Any, arrangement: Any, direction: Any) -> NDArray[np.intp]:
        """Flat beam index of echoes given their pose, arrangement and direction (+1/-1)."""
        shape = self.x.shape
        d = np.where(np.asarray(direction) > 0, 0, 1)
        return np.ravel_multi_index((np.asarray(pose), np.asarray(arrangement), d), shape)


def beams_from_poses(pose: Any, arrangement: Any, generator_offset: Any) -> Beams:
    """Beam geometry of every (pose, arrangement, direction).

    Parameters
    ----------
    pose : (P, 3) float, x m, y m, heading rad
    arrangement : (A,) float, rad, EMAT-set direction relative to the heading
    generator_offset : (2,) float, m, generator in the sensor frame
    """
    pose = np.asarray(pose, dtype=float).reshape(-1, 3)
    arr = np.asarray(arrangement, dtype=float).reshape(-1)
    ang = beam_angles(pose, arr)  # (P, A) sensor x axis, world
    gen = sensor_to_world(pose, arr, generator_offset)  # (P, A, 2)
    theta = np.stack([ang, ang + np.pi], axis=-1)
    return Beams(
        x=np.repeat(gen[:, :, None, 0], 2, axis=2),
        y=np.repeat(gen[:, :, None, 1], 2, axis=2),
        theta=wrap_angle(theta),
    )


def specular_candidates(
    truth: TrueGeometry, x: Any, y: Any, theta: Any, *, beta: float
) -> NDArray[np.float64]:
    """True perpendicular range of every segment from every beam, inf where not seen.

    Parameters
    ----------
    truth : TrueGeometry
    x, y : (n,) float, m, generator positions
    theta : (n,) float, rad, beam directions
    beta : float, rad, beam half-angle

    Returns
    -------
    (n, m) float64, m
        ``d[i, j]`` is the distance from generator i to the foot on segment j when
        segment j is a specular candidate of beam i (module docstring), else inf.
    """
    x = np.asarray(x, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(-1)
    theta = np.asarray(theta, dtype=float).reshape(-1)
    seg = truth.segments
    n, m = len(x), len(seg)
    out = np.full((n, m), np.inf)
    if n == 0 or m == 0:
        return out
    p0 = seg[:, :2]
    u = seg[:, 2:] - p0
    length = np.hypot(u[:, 0], u[:, 1])
    u = u / np.where(length > 0, length, 1.0)[:, None]
    gx = x[:, None] - p0[None, :, 0]
    gy = y[:, None] - p0[None, :, 1]
    t = gx * u[None, :, 0] + gy * u[None, :, 1]  # (n, m) foot parameter along the segment
    fx = p0[None, :, 0] + t * u[None, :, 0]
    fy = p0[None, :, 1] + t * u[None, :, 1]
    vx, vy = fx - x[:, None], fy - y[:, None]
    d = np.hypot(vx, vy)
    eps = 1e-9
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_off = (vx * np.cos(theta)[:, None] + vy * np.sin(theta)[:, None]) / d
    ok = (t >= -eps) & (t <= length[None, :] + eps) & (d > eps) & (length[None, :] > 0)
    ok &= cos_off >= np.cos(beta) - 1e-12
    if truth.plate is not None and ok.any():
        import shapely

        area = truth.plate.buffer(1e-6)
        shapely.prepare(area)
        ii, jj = np.nonzero(ok)
        coords = np.stack(
            [np.column_stack([x[ii], y[ii]]), np.column_stack([fx[ii, jj], fy[ii, jj]])], axis=1
        )
        lines = shapely.linestrings(coords)
        inside = shapely.covers(area, lines)
        ok[ii[~inside], jj[~inside]] = False
    out[ok] = d[ok]
    return out


@dataclass(frozen=True)
class RangeMatch:
    """Each echo's match.

    Attributes
    ----------
    measured : (n,) float64, m
    true : (n,) float64, m; NaN for outliers
    segment : (n,) int64, index into the truth segments; -1 for outliers
    kind : (n,) str, kind of the matched segment; "" for outliers
    """

    measured: NDArray[np.float64]
    true: NDArray[np.float64]
    segment: NDArray[np.int64]
    kind: NDArray[np.str_]

    @property
    def matched(self) -> NDArray[np.bool_]:
        return self.segment >= 0

    @property
    def error(self) -> NDArray[np.float64]:
        """measured - true, m; NaN for outliers."""
        return self.measured - self.true


def match_echoes(
    truth: TrueGeometry,
    x: Any,
    y: Any,
    theta: Any,
    measured: Any,
    *,
    beta: float,
    gate: float = DEFAULTS.range_gate,
) -> RangeMatch:
    """Match echoes to their true specular reflectors.

    Parameters
    ----------
    truth : TrueGeometry
    x, y : (n,) float, m, generator position of each echo (true geometry)
    theta : (n,) float, rad, beam direction of each echo
    measured : (n,) float, m, measured range
    beta : float, rad, beam half-angle
    gate : float, m, largest |measured - true| of a match

    Returns
    -------
    RangeMatch
    """
    measured = np.asarray(measured, dtype=float).reshape(-1)
    if gate <= 0:
        raise EvalInputError(f"range gate must be positive (got {gate} m)")
    cand = specular_candidates(truth, x, y, theta, beta=beta)
    n = len(measured)
    true = np.full(n, np.nan)
    segment = np.full(n, -1, dtype=np.int64)
    if cand.shape[1] and n:
        diff = np.abs(cand - measured[:, None])
        j = np.argmin(diff, axis=1)
        best = diff[np.arange(n), j]
        hit = best <= gate
        true[hit] = cand[np.arange(n), j][hit]
        segment[hit] = j[hit]
    kind = np.where(segment >= 0, truth.kind[np.maximum(segment, 0)] if len(truth) else "", "")
    return RangeMatch(measured, true, segment, np.asarray(kind, dtype=str))


def miss_counts(
    truth: TrueGeometry,
    beams: Beams,
    echo_beam: Any,
    match: RangeMatch,
    *,
    beta: float,
    z_max: float,
    echoes_per_direction: int,
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Expected and missed specular reflections per beam and segment kind.

    A beam expects its ``echoes_per_direction`` nearest specular candidates within
    ``z_max`` (candidates at the same range, e.g. collinear pieces, count once); each that
    no echo of that beam was matched to is missed.

    Returns
    -------
    expected, missed : (P, A, 2, K) int64
        Counts per beam and kind, K = len(FEATURE_KINDS).
    """
    shape = beams.x.shape
    cand = specular_candidates(
        truth, beams.x.ravel(), beams.y.ravel(), beams.theta.ravel(), beta=beta
    )
    nb = cand.shape[0]
    kinds = list(FEATURE_KINDS)
    kind_idx = np.array([kinds.index(k) for k in truth.kind], dtype=np.intp)
    expected = np.zeros((nb, len(kinds)), dtype=np.int64)
    missed = np.zeros((nb, len(kinds)), dtype=np.int64)
    echo_beam = np.asarray(echo_beam, dtype=np.intp).reshape(-1)
    found: dict[int, list[float]] = {}
    for b, t in zip(echo_beam[match.matched], match.true[match.matched], strict=True):
        found.setdefault(int(b), []).append(float(t))
    for b in range(nb):
        row = cand[b]
        (js,) = np.nonzero(np.isfinite(row) & (row <= z_max))
        if not len(js):
            continue
        js = js[np.argsort(row[js], kind="stable")]
        taken: list[float] = []
        for j in js:
            r = float(row[j])
            if any(abs(r - q) <= _SAME for q in taken):
                continue
            taken.append(r)
            expected[b, kind_idx[j]] += 1
            if not any(abs(r - q) <= _SAME for q in found.get(b, [])):
                missed[b, kind_idx[j]] += 1
            if len(taken) >= echoes_per_direction:
                break
    return expected.reshape(*shape, len(kinds)), missed.reshape(*shape, len(kinds))


def range_statistics(errors: Any) -> dict[str, float]:
    """n, bias, sigma (1 sigma, ddof=1), RMSE and p95 of |error| of range errors.

    Parameters
    ----------
    errors : (n,) float, any length unit (the results are in the same unit); NaNs ignored

    Returns
    -------
    dict with ``n`` (int as float is avoided: int), ``bias``, ``sigma``, ``rmse``, ``p95``;
    undefined values (too few errors) are NaN.
    """
    e = np.asarray(errors, dtype=float).reshape(-1)
    e = e[np.isfinite(e)]
    n = int(e.size)
    nan = float("nan")
    return {
        "n": n,
        "bias": float(np.mean(e)) if n else nan,
        "sigma": float(np.std(e, ddof=1)) if n >= 2 else nan,
        "rmse": float(np.sqrt(np.mean(e**2))) if n else nan,
        "p95": float(np.percentile(np.abs(e), 95)) if n else nan,
    }


def error_histogram(
    errors: Any, *, bins: int = DEFAULTS.histogram_bins
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Histogram over the errors' own range with ``bins`` equal bins (Fig. 14b: 7).

    Returns ``(edges, counts)`` in the unit of ``errors``; empty arrays when there are none.
    """
    e = np.asarray(errors, dtype=float).reshape(-1)
    e = e[np.isfinite(e)]
    if not e.size:
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    counts, edges = np.histogram(e, bins=bins)
    return edges.astype(float), counts.astype(np.int64)


def fine_histogram(
    errors: Any, *, width: float, max_bins: int = 400
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Histogram with bins of ``width`` on a grid aligned to multiples of ``width``
    (widened by whole multiples if more than ``max_bins`` would be needed)."""
    e = np.asarray(errors, dtype=float).reshape(-1)
    e = e[np.isfinite(e)]
    if not e.size:
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    lo = np.floor(e.min() / width)
    hi = np.floor(e.max() / width) + 1
    k = max(1, int(np.ceil((hi - lo) / max_bins)))
    edges = np.arange(lo, hi + k, k) * width
    counts, edges = np.histogram(e, bins=edges)
    return edges, counts.astype(np.int64)


@dataclass(frozen=True)
class RangeResult:
    """Range evaluation of one map's echoes.

    Attributes
    ----------
    match : RangeMatch
    arrangement : (n,) int, arrangement index of each echo
    crosses_weld : (n,) bool, the matched echo's path crosses a weld it was not reflected by
    expected, missed : (P, A, 2, K) int64, see :func:`miss_counts`
    arrangement_deg : (A,) float, arrangement angles, degrees
    settings : dict, gate (m), beta (rad), z_max (m), echoes_per_direction, true_pose (bool)
    """

    match: RangeMatch
    arrangement: NDArray[np.int64]
    crosses_weld: NDArray[np.bool_]
    expected: NDArray[np.int64]
    missed: NDArray[np.int64]
    arrangement_deg: NDArray[np.float64]
    settings: dict[str, Any]

    def _summary(self, sel: NDArray[np.bool_], exp: int, mis: int) -> dict[str, float]:
        m = self.match
        st = range_statistics(m.error[sel & m.matched])
        n_all = int(sel.sum())
        n_out = int((sel & ~m.matched).sum())
        return {
            "n": st["n"],
            "bias_mm": st["bias"] * 1e3,
            "sigma_mm": st["sigma"] * 1e3,
            "rmse_mm": st["rmse"] * 1e3,
            "p95_mm": st["p95"] * 1e3,
            "outlier_rate": n_out / n_all if n_all else float("nan"),
            "miss_rate": mis / exp if exp else float("nan"),
        }

    def summary(self) -> dict[str, Any]:
        """The ``range`` section of the scores JSON (mm), with the 7-bin histogram."""
        sel = np.ones(len(self.match.measured), dtype=bool)
        out: dict[str, Any] = self._summary(sel, int(self.expected.sum()), int(self.missed.sum()))
        edges, counts = error_histogram(self.match.error * 1e3)
        out["histogram"] = {"edges_mm": edges.tolist(), "counts": counts.tolist()}
        return out

    def fine_histogram(self) -> dict[str, list[float] | list[int]]:
        width = float(self.settings.get("fine_bin", DEFAULTS.fine_bin)) * 1e3
        edges, counts = fine_histogram(self.match.error * 1e3, width=width)
        return {"edges_mm": edges.tolist(), "counts": counts.tolist()}

    def breakdown(self) -> dict[str, Any]:
        """Statistics per arrangement (key: degrees), per matched feature kind, and per
        path (``clear`` or ``through_weld``: the matched echo crossed a weld on its way).

        Per kind and path, ``outlier_rate`` is undefined (an outlier has neither) and is
        omitted; per path so is ``miss_rate``. ``robust`` gives the median error and
        1.4826 x the median absolute deviation (a sigma that ignores the tail), in mm.
        """
        per_arr: dict[str, dict[str, float]] = {}
        for a, deg in enumerate(self.arrangement_deg):
            sel = self.arrangement == a
            per_arr[f"{deg:g}"] = self._summary(
                sel, int(self.expected[:, a].sum()), int(self.missed[:, a].sum())
            )
        per_kind: dict[str, dict[str, float]] = {}
        for k, kind in enumerate(FEATURE_KINDS):
            sel = self.match.kind == kind
            exp = int(self.expected[..., k].sum())
            if not sel.any() and not exp:
                continue
            s = self._summary(sel, exp, int(self.missed[..., k].sum()))
            s.pop("outlier_rate")
            per_kind[kind] = s
        per_path: dict[str, dict[str, float]] = {}
        for name, sel in (("clear", ~self.crosses_weld), ("through_weld", self.crosses_weld)):
            if (sel & self.match.matched).any():
                st = self._summary(sel & self.match.matched, 0, 0)
                for key in ("outlier_rate", "miss_rate"):
                    st.pop(key)
                per_path[name] = st
        e = self.match.error[self.match.matched] * 1e3
        robust = {
            "median_mm": float(np.median(e)) if e.size else float("nan"),
            "sigma_mad_mm": float(1.4826 * np.median(np.abs(e - np.median(e))))
            if e.size
            else float("nan"),
        }
        return {"arrangement": per_arr, "kind": per_kind, "path": per_path, "robust": robust}


def _crosses_weld(
    truth: TrueGeometry, x: Any, y: Any, theta: Any, match: RangeMatch
) -> NDArray[np.bool_]:
    """Matched echoes whose generator -> foot path crosses a weld other than the reflector."""
    out = np.zeros(len(match.measured), dtype=bool)
    welds = np.nonzero(truth.kind == "weld")[0]
    idx = np.nonzero(match.matched)[0]
    if not len(welds) or not len(idx):
        return out
    import shapely

    x, y, theta = (np.asarray(v, dtype=float).reshape(-1) for v in (x, y, theta))
    seg = truth.segments[match.segment[idx]]
    d = seg[:, 2:] - seg[:, :2]
    t = ((x[idx] - seg[:, 0]) * d[:, 0] + (y[idx] - seg[:, 1]) * d[:, 1]) / np.sum(d * d, axis=1)
    fx, fy = seg[:, 0] + t * d[:, 0], seg[:, 1] + t * d[:, 1]
    lines = shapely.linestrings(
        np.stack([np.column_stack([x[idx], y[idx]]), np.column_stack([fx, fy])], axis=1)
    )
    for w in welds:
        wl = shapely.LineString(truth.segments[w].reshape(2, 2))
        hit = shapely.intersects(lines, wl) & (match.segment[idx] != w)
        out[idx[hit]] = True
    return out


def _column(echoes: Mapping[str, Any], name: str) -> NDArray[Any]:
    if name not in echoes:
        raise EvalInputError(f"map echoes table lacks column {name!r}")
    return np.asarray(echoes[name])


def evaluate_ranges(
    truth: TrueGeometry,
    echoes: Mapping[str, Any],
    *,
    pose: Any,
    arrangement: Any,
    generator_offset: Any,
    beta: float,
    true_pose: Any | None = None,
    gate: float = DEFAULTS.range_gate,
    z_max: float = DEFAULTS.z_max,
    echoes_per_direction: int = DEFAULTS.echoes_per_direction,
) -> RangeResult:
    """Match a map's echoes and count misses.

    Parameters
    ----------
    truth : TrueGeometry
    echoes : mapping of columns
        ``pose`` (int), ``arrangement`` (int), ``direction`` (+1/-1), ``range`` (m), and
        optionally ``x``, ``y`` (m), ``theta`` (rad) of the believed beam.
    pose : (P, 3) believed poses (x m, y m, heading rad)
    arrangement : (A,) rad
    generator_offset : (2,) m
    beta : float, rad
    true_pose : (P, 3) or None
        True poses; when given, beams are placed there (the geometry the waves saw).
    gate, z_max : float, m
    echoes_per_direction : int
    """
    p = _column(echoes, "pose").astype(np.intp)
    a = _column(echoes, "arrangement").astype(np.intp)
    d = _column(echoes, "direction")
    r = _column(echoes, "range").astype(float)
    n_pose = np.asarray(pose).reshape(-1, 3).shape[0]
    n_arr = np.asarray(arrangement).reshape(-1).shape[0]
    if len(p) and (p.min() < 0 or p.max() >= n_pose or a.min() < 0 or a.max() >= n_arr):
        raise EvalInputError(
            f"map echoes refer to pose/arrangement indices outside the dataset "
            f"({n_pose} poses, {n_arr} arrangements); is it the map of this dataset?"
        )
    geometry = true_pose if true_pose is not None else pose
    beams = beams_from_poses(geometry, arrangement, generator_offset)
    ib = beams.index(p, a, d)
    if true_pose is None and all(c in echoes for c in ("x", "y", "theta")):
        ex, ey, et = (np.asarray(echoes[c], dtype=float) for c in ("x", "y", "theta"))
    else:
        ex, ey, et = beams.x.ravel()[ib], beams.y.ravel()[ib], beams.theta.ravel()[ib]
    match = match_echoes(truth, ex, ey, et, r, beta=beta, gate=gate)
    crosses = _crosses_weld(truth, ex, ey, et, match)
    expected, missed = miss_counts(
        truth, beams, ib, match, beta=beta, z_max=z_max, echoes_per_direction=echoes_per_direction
    )
    return RangeResult(
        match=match,
        arrangement=a.astype(np.int64),
        crosses_weld=crosses,
        expected=expected,
        missed=missed,
        arrangement_deg=np.degrees(np.asarray(arrangement, dtype=float).reshape(-1)),
        settings={
            "gate": gate,
            "beta": beta,
            "z_max": z_max,
            "echoes_per_direction": int(echoes_per_direction),
            "true_pose": true_pose is not None,
        },
    )
