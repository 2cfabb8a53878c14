"""The true geometry a map or a range is scored against.

:class:`TrueGeometry` holds the reflector segments (boundaries and welds, with their kind)
and the plate polygon. It comes from a dataset's ``truth/reflectors`` table and its
``scenario_toml`` attribute (:func:`truth_from_dataset`), from a scenario
(:func:`truth_from_scenario`), or from arrays built by hand (tests, measured data with a
surveyed geometry). All coordinates are world metres (docs/design.md, "Frames and the grid").
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from shapely.geometry import Polygon

from .errors import EvalInputError

__all__ = [
    "BOUNDARY_KINDS",
    "FEATURE_KINDS",
    "TrueGeometry",
    "truth_from_dataset",
    "truth_from_scenario",
    "truth_from_segments",
]

#: Kinds that make up the plate boundary (recall is measured over these).
BOUNDARY_KINDS = ("outer", "hole", "cut")
#: Every reflector kind, in report order.
FEATURE_KINDS = ("outer", "hole", "cut", "weld")


@dataclass(frozen=True)
class TrueGeometry:
    """True reflector segments and plate polygon.

    Attributes
    ----------
    segments : (n, 4) float64, m
        ``x0, y0, x1, y1`` of each segment.
    kind : (n,) str
        ``"outer"``, ``"hole"``, ``"cut"`` or ``"weld"``.
    plate : shapely Polygon or None
        The plate area (with holes). None when unknown (then line-of-sight and
        inside-the-plate tests are skipped and coverage is undefined).
    """

    segments: NDArray[np.float64]
    kind: NDArray[np.str_]
    plate: Polygon | None

    def __post_init__(self) -> None:
        seg = np.asarray(self.segments, dtype=np.float64).reshape(-1, 4)
        kind = np.asarray(self.kind, dtype=str).reshape(-1)
        if len(kind) != len(seg):
            raise EvalInputError(
                f"truth: {len(seg)} segments but {len(kind)} kinds; give one kind per segment"
            )
        bad = sorted(set(kind.tolist()) - set(FEATURE_KINDS))
        if bad:
            raise EvalInputError(
                f"truth: unknown reflector kind(s) {bad}; expected one of {list(FEATURE_KINDS)}"
            )
        object.__setattr__(self, "segments", seg)
        object.__setattr__(self, "kind", kind)

    def __len__(self) -> int:
        return len(self.segments)

    def select(self, kinds: Sequence[str]) -> NDArray[np.bool_]:
        """Boolean mask of the segments whose kind is in ``kinds``."""
        return np.isin(self.kind, list(kinds))

    def kinds_present(self) -> list[str]:
        """Kinds that occur, in :data:`FEATURE_KINDS` order."""
        have = set(self.kind.tolist())
        return [k for k in FEATURE_KINDS if k in have]

    def moved(self, rotation: Any, translation: Any) -> TrueGeometry:
        """The same geometry after the rigid motion ``x -> R x + t`` (``rotation`` a
        (2, 2) rotation matrix, ``translation`` (2,) m): segments and plate polygon."""
        r = np.asarray(rotation, dtype=np.float64).reshape(2, 2)
        t = np.asarray(translation, dtype=np.float64).reshape(2)
        ends = self.segments.reshape(-1, 2) @ r.T + t
        plate = None
        if self.plate is not None:
            from shapely.affinity import affine_transform

            coeffs = [r[0, 0], r[0, 1], r[1, 0], r[1, 1], t[0], t[1]]
            plate = affine_transform(self.plate, coeffs)
        return TrueGeometry(ends.reshape(-1, 4), self.kind.copy(), plate)


def truth_from_segments(
    segments: Any, kind: Sequence[str], *, plate: Polygon | None = None
) -> TrueGeometry:
    """Build a :class:`TrueGeometry` from (n, 4) segments in metres and their kinds."""
    return TrueGeometry(np.asarray(segments, dtype=float), np.asarray(kind, dtype=str), plate)


def truth_from_scenario(scenario: Any) -> TrueGeometry:
    """The true geometry of a :class:`scenarios.Scenario`."""
    import scenarios

    r = scenarios.reflectors(scenario)
    seg = np.column_stack([r.x0, r.y0, r.x1, r.y1])
    return TrueGeometry(seg, np.asarray(r.kind, dtype=str), scenarios.plate_polygon(scenario.plate))


def _polygon_from_boundary(table: Mapping[str, NDArray[Any]]) -> Polygon | None:
    """Plate polygon from boundary segments alone (measured data with a surveyed outline).

    Uses the ``group`` column (0 = outline, 1.. = holes) when present, else polygonises
    the segments and takes the largest face.
    """
    import shapely
    from shapely.ops import polygonize

    kind = np.asarray(table["kind"], dtype=str)
    b = np.isin(kind, BOUNDARY_KINDS)
    if not b.any():
        return None
    seg = np.column_stack([np.asarray(table[c], dtype=float)[b] for c in ("x0", "y0", "x1", "y1")])
    if "group" in table:
        group = np.asarray(table["group"])[b]
        rings = []
        for g in sorted(set(group.tolist())):
            s = seg[group == g]
            rings.append([(x, y) for x, y in s[:, :2]])
        if 0 in set(group.tolist()) and len(rings[0]) >= 3:
            poly = Polygon(rings[0], [r for r in rings[1:] if len(r) >= 3])
            if poly.is_valid:
                return shapely.geometry.polygon.orient(poly, sign=1.0)
    lines = [((x0, y0), (x1, y1)) for x0, y0, x1, y1 in seg]
    faces = list(polygonize(lines))
    if not faces:
        return None
    return max(faces, key=lambda p: p.area)


def truth_from_dataset(ds: Any) -> TrueGeometry:
    """The true geometry of a dataset read by ``ogm.read_dataset``.

    Segments come from ``truth/reflectors``; the plate polygon from the dataset's
    ``scenario_toml`` (simulated data) or, for measured data without one, from the
    boundary segments.

    Raises
    ------
    EvalInputError
        The dataset has no ``truth/reflectors`` table (measured data without a surveyed
        geometry cannot be scored).
    """
    truth = getattr(ds, "truth", None)
    table = getattr(truth, "reflectors", None) if truth is not None else None
    path = getattr(ds, "path", "dataset")
    if not table or "x0" not in table:
        raise EvalInputError(
            f"{path}: no truth/reflectors table; scoring needs the true geometry "
            "(simulate the data, or add a surveyed truth/reflectors table)"
        )
    try:
        seg = np.column_stack([np.asarray(table[c], dtype=float) for c in ("x0", "y0", "x1", "y1")])
        kind = np.asarray(table["kind"], dtype=str)
    except KeyError as e:
        raise EvalInputError(f"{path}: truth/reflectors lacks column {e.args[0]!r}") from None
    plate: Polygon | None = None
    toml_text = getattr(ds, "attrs", {}).get("scenario_toml")
    if toml_text:
        import scenarios

        plate = scenarios.plate_polygon(scenarios.loads(str(toml_text)).plate)
    else:
        plate = _polygon_from_boundary(table)
    return TrueGeometry(seg, kind, plate)
