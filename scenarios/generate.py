"""A seeded, pure generator of benchmark plates (docs/suite.md, issue 17).

``generate(seed)`` draws one plate scenario from ``np.random.default_rng([GENERATOR_VERSION,
seed, 1 + attempt])``: an outline (rectangle, convex polygon, L/T/U shape, chamfered or
rounded rectangle), 0-3 holes (rectangle, 12-16-gon circle, slot), 0-2 butt welds from
edge to edge, a robot path (boustrophedon or random walk of straight legs), the
arrangements, the SNR and the error-source levels, every key taken from the built-in
templates (``scenarios/builtin/*.toml``). The same seed gives the same TOML text: only
numpy's ``Generator`` (PCG64, a stable stream) and shapely (GEOS) geometry are used, and
every coordinate the draw produces is rounded to 0.1 mm (weld ends, which lie
on the outline, to 1e-10 m) before the geometry checks. Another GEOS could move a
buffer or an intersection by a rounding error and so, rarely, a decision: the pinned
hashes of ``tests/scenarios/test_generate.py`` catch that.

A draw that breaks a rule (a hole too close to the outline or to another hole, a weld
crossing a hole, a path leg leaving the free region, too many poses) is rejected and the
whole plate drawn again from the next ``attempt`` (the outline and path families, drawn
once from ``default_rng([GENERATOR_VERSION, seed])``, are kept): deterministic, and
never invalid.
The rules (all distances in metres):

- holes lie at least :data:`HOLE_CLEARANCE` inside the outline and :data:`HOLE_GAP`
  apart;
- a weld is a straight chord of the outline from edge to edge, at least
  :data:`WELD_HOLE_GAP` from every hole, :data:`WELD_GAP` from the other weld and
  :data:`WELD_MIN_LENGTH` long; its bead is parabolic, 16-24 mm wide, cap 1.5-2.5 mm and
  root 0.75-1.25 mm, the range over which SH0 at 128 kHz sees it (docs/physics.md,
  section 10: a root of 0.75 mm or more traps SH1 in the bead and couples it to SH0);
- every point of the robot path (so every pose) is at least :data:`PATH_CLEARANCE` from
  the plate boundary (outline and holes), more where the template has a dead zone
  (``dead_zone * c_T / 2 + 3 cm``, so no first echo falls inside it); the path crosses
  welds, as a crawler drives over a weld bead (``paper-lab-plate-v1`` does too);
- the path covers the plate: the area within :data:`COVER_RADIUS` of the path is at least
  :data:`MIN_COVERAGE` of the plate's area;
- at most :data:`MAX_POSES` poses, steps of 2-5 cm; the record lasts
  ``2 x diagonal / c_T`` plus :data:`RECORD_MARGIN` (every first-order echo arrives).

Examples
--------
>>> from scenarios.generate import generate
>>> plate = generate(0)
>>> plate.scenario.id
'gen1-s000000-v1'
>>> generate(0).toml == plate.toml
True
"""

from __future__ import annotations

import math
import textwrap
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import LineString, MultiLineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from . import _model as m
from ._registry import loads
from ._toml_out import to_toml
from .errors import ScenarioError, ScenarioWarning
from .poses import robot_poses

__all__ = [
    "GENERATOR_VERSION",
    "OUTLINE_KINDS",
    "HOLE_KINDS",
    "PATH_KINDS",
    "GeneratedPlate",
    "GenerationError",
    "generate",
    "plate_id",
]

#: Bumped whenever a seed would give another plate: a suite names the version it uses.
GENERATOR_VERSION = 1
OUTLINE_KINDS = ("rectangle", "convex", "l-shape", "t-shape", "u-shape", "chamfered", "rounded")
HOLE_KINDS = ("rectangle", "circle", "slot")
PATH_KINDS = ("boustrophedon", "random-walk")
#: Probabilities of 0, 1, 2, 3 holes and of 0, 1, 2 welds.
HOLE_COUNT_P = (0.25, 0.3, 0.25, 0.2)
WELD_COUNT_P = (0.45, 0.35, 0.2)

#: Bounding box of an outline, m (x extent, y extent): small enough that a plate
#: simulates in seconds, large enough for a path between its holes.
SIZE_X = (0.7, 1.5)
SIZE_Y = (0.5, 1.1)
#: Smallest width of an arm of an L/T/U shape, m.
MIN_ARM = 0.3
#: Distances of the rules in the module docstring, m.
HOLE_CLEARANCE = 0.1
HOLE_GAP = 0.1
WELD_HOLE_GAP = 0.06
WELD_GAP = 0.15
WELD_MIN_LENGTH = 0.3
PATH_CLEARANCE = 0.08
#: The free region is the plate shrunk by the clearance plus this, m: the margin absorbs
#: the 0.1 mm rounding of the waypoints, so the stated clearance holds exactly.
FREE_MARGIN = 0.001
COVER_RADIUS = 0.15
MIN_COVERAGE = 0.5
MAX_POSES = 150
STEPS = (0.02, 0.03, 0.04, 0.05)
RECORD_MARGIN = 0.2e-3
#: Rejected draws before giving up (never reached over the tested seeds); after every
#: FEWER_EVERY rejected draws the plate asks for one hole and one weld fewer.
MAX_ATTEMPTS = 200
FEWER_EVERY = 40
#: Decimals of a coordinate in metres (0.1 mm); weld ends, on the outline, keep 10.
DECIMALS = 4

#: The two transducer / excitation templates of the built-ins: the commercial 25 mm PPM
#: EMAT at 128 kHz (tank-floor-v1, l-plate-v1) and the miniaturised 22 mm one at
#: 145.5 kHz with its 60 us dead zone (paper-lab-plate-v1).
TEMPLATES: dict[str, dict[str, Any]] = {
    "emat25": {
        "transducer": m.Transducer(
            wavelength=0.025, periods=6, aperture=0.030,
            generator=(0.0, 0.0), receivers=((0.025, 0.04), (-0.025, 0.04)),
        ),
        "excitation": m.Excitation(frequency=128e3, cycles=4, window="hann"),
        "dead_zone": 0.0,
        "echoes_per_direction": 2,
    },
    "emat22": {
        "transducer": m.Transducer(
            wavelength=0.022, periods=3, aperture=0.022,
            generator=(0.0, 0.0), receivers=((0.025, 0.04), (-0.025, 0.04)),
        ),
        "excitation": m.Excitation(frequency=145454.5, cycles=4, window="hann"),
        "dead_zone": 60e-6,
        "echoes_per_direction": 1,
    },
}  # fmt: skip
MATERIAL = m.Material(shear_velocity=3200.0, poisson_ratio=0.29, density=7850.0)
THICKNESS = 0.010
#: SNR range, dB (the built-ins span 30-40 dB; 24 dB is a harder plate).
SNR_DB = (24.0, 40.0)
#: Upper ends of the error sources when a plate has them (paper-lab-plate-v2's levels).
ERROR_LEVELS = {
    "odometry_translation": 0.002,
    "odometry_heading_deg": 0.2,
    "odometry_scale": 0.005,
    "velocity_error": 0.003,
    "temperature_offset": 2.0,
    "placement_tolerance": 0.0005,
    "coupling_db": 1.0,
}
ARRANGEMENTS = (((0.0, 45.0, 90.0), 0.7), ((0.0, 90.0), 0.15), ((0.0, 60.0, 120.0), 0.15))


class GenerationError(RuntimeError):
    """No valid plate in :data:`MAX_ATTEMPTS` draws (a bug in the generator's ranges)."""


class _Reject(Exception):
    """This draw breaks a rule; draw the plate again."""


@dataclass(frozen=True)
class GeneratedPlate:
    """One generated plate.

    Attributes
    ----------
    seed : int
    scenario : Scenario, as :func:`scenarios.loads` reads :attr:`toml` back
    toml : str, the scenario file (bit-identical for a seed and generator version)
    features : dict, what was drawn (outline kind, hole kinds, welds, path kind, ...)
    """

    seed: int
    scenario: m.Scenario
    toml: str
    features: dict[str, Any]


def plate_id(seed: int) -> str:
    """The scenario id of the plate of ``seed``: ``gen<version>-s<seed>-v1``."""
    return f"gen{GENERATOR_VERSION}-s{seed:06d}-v1"


def _q(v: float) -> float:
    """Rounded to :data:`DECIMALS` (0.1 mm), as a plain float."""
    return float(round(v, DECIMALS)) + 0.0  # + 0.0: no "-0.0" in the file


def _ring(pts: Any) -> m.Ring:
    ring = tuple((_q(x), _q(y)) for x, y in pts)
    out: list[m.Point] = []
    for p in ring:  # rounding may merge neighbours
        if not out or p != out[-1]:
            out.append(p)
    if len(out) > 1 and out[0] == out[-1]:
        out.pop()
    return tuple(out)


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    """Uniform in [lo, hi); an empty range rejects the draw (a shape too small for it)."""
    if hi < lo:
        raise _Reject(f"empty range [{lo:g}, {hi:g})")
    return float(rng.uniform(lo, hi))


# --- outlines -------------------------------------------------------------------------


def _rectangle(w: float, h: float) -> list[tuple[float, float]]:
    return [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]


def _convex(rng: np.random.Generator, w: float, h: float) -> list[tuple[float, float]]:
    """5-8 points on a jittered ellipse, their hull scaled into the w x h box."""
    n = int(rng.integers(5, 9))
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(0.8, 1.0, n)
    pts = np.column_stack([r * np.cos(ang), r * np.sin(ang)])
    hull = np.asarray(shapely.convex_hull(shapely.multipoints(pts)).exterior.coords)[:-1]
    lo, hi = hull.min(axis=0), hull.max(axis=0)
    hull = (hull - lo) / (hi - lo) * np.array([w, h])
    return [(float(x), float(y)) for x, y in hull]


def _l_shape(rng: np.random.Generator, w: float, h: float) -> list[tuple[float, float]]:
    a = _u(rng, MIN_ARM, 0.6 * w)  # width of the vertical leg
    b = _u(rng, MIN_ARM, 0.6 * h)  # height of the horizontal leg
    return [(0.0, 0.0), (w, 0.0), (w, b), (a, b), (a, h), (0.0, h)]


def _t_shape(rng: np.random.Generator, w: float, h: float) -> list[tuple[float, float]]:
    b = _u(rng, MIN_ARM, 0.55 * h)  # height of the bar (at the top)
    s = _u(rng, MIN_ARM, 0.6 * w)  # width of the stem
    x0 = _u(rng, 0.15 * w, w - s - 0.15 * w) if w - s > 0.3 * w else (w - s) / 2
    return [(x0, 0.0), (x0 + s, 0.0), (x0 + s, h - b), (w, h - b), (w, h), (0.0, h),
            (0.0, h - b), (x0, h - b)]  # fmt: skip


def _u_shape(rng: np.random.Generator, w: float, h: float) -> list[tuple[float, float]]:
    b = _u(rng, MIN_ARM, 0.5 * h)  # height of the base
    a1 = _u(rng, MIN_ARM, 0.4 * w)  # widths of the two arms
    a2 = _u(rng, MIN_ARM, 0.4 * w)
    if w - a1 - a2 < 0.2:
        raise _Reject("U gap too narrow")
    return [(0.0, 0.0), (w, 0.0), (w, h), (w - a2, h), (w - a2, b), (a1, b), (a1, h),
            (0.0, h)]  # fmt: skip


def _chamfered(
    rng: np.random.Generator, w: float, h: float
) -> tuple[list[tuple[float, float]], list[int]]:
    """A rectangle with 1-2 corners cut off at an angle; the cuts are ``cut`` edges."""
    corners = _rectangle(w, h)
    k = int(rng.integers(1, 3))
    cut = set(rng.choice(4, size=k, replace=False).tolist())
    pts: list[tuple[float, float]] = []
    cuts: list[int] = []
    for i, (x, y) in enumerate(corners):
        if i not in cut:
            pts.append((x, y))
            continue
        prev, nxt = np.array(corners[i - 1]), np.array(corners[(i + 1) % 4])
        c = np.array([x, y])
        d1, d2 = _u(rng, 0.1, 0.3), _u(rng, 0.1, 0.3)
        a = c + (prev - c) / np.linalg.norm(prev - c) * d1
        b = c + (nxt - c) / np.linalg.norm(nxt - c) * d2
        cuts.append(len(pts))  # edge a -> b
        pts += [(float(a[0]), float(a[1])), (float(b[0]), float(b[1]))]
    return pts, cuts


def _rounded(rng: np.random.Generator, w: float, h: float) -> list[tuple[float, float]]:
    """A rectangle with 1-4 corners rounded, each arc as 3-4 short chords."""
    corners = _rectangle(w, h)
    k = int(rng.integers(1, 5))
    rounded = set(rng.choice(4, size=k, replace=False).tolist())
    pts: list[tuple[float, float]] = []
    for i, (x, y) in enumerate(corners):
        if i not in rounded:
            pts.append((x, y))
            continue
        r = _u(rng, 0.05, 0.15)
        n = int(rng.integers(3, 5))
        sx = 1.0 if x == 0.0 else -1.0
        sy = 1.0 if y == 0.0 else -1.0
        cx, cy = x + sx * r, y + sy * r
        # the arc runs counter-clockwise from the edge before the corner to the one after
        a0 = {0: math.pi, 1: -math.pi / 2, 2: 0.0, 3: math.pi / 2}[i]
        for j in range(n + 1):
            t = a0 + (math.pi / 2) * j / n
            pts.append((cx + r * math.cos(t), cy + r * math.sin(t)))
    return pts


def _outline(rng: np.random.Generator, kind: str) -> tuple[str, m.Ring, tuple[int, ...]]:
    w, h = _u(rng, *SIZE_X), _u(rng, *SIZE_Y)
    cuts: list[int] = []
    if kind == "rectangle":
        pts = _rectangle(w, h)
    elif kind == "convex":
        pts = _convex(rng, w, h)
    elif kind == "l-shape":
        pts = _l_shape(rng, w, h)
    elif kind == "t-shape":
        pts = _t_shape(rng, w, h)
    elif kind == "u-shape":
        pts = _u_shape(rng, w, h)
    elif kind == "chamfered":
        pts, cuts = _chamfered(rng, w, h)
    else:
        pts = _rounded(rng, w, h)
    ring = _ring(pts)
    if len(ring) != len(pts):
        raise _Reject("outline points merged")
    poly = Polygon(ring)
    if not poly.is_valid or poly.area <= 0:
        raise _Reject("invalid outline")
    edges = np.hypot(*np.diff(np.array(ring + ring[:1]), axis=0).T)
    if edges.min() < 0.01:
        raise _Reject("outline edge shorter than 1 cm")
    return kind, ring, tuple(cuts)


# --- holes ----------------------------------------------------------------------------


def _rotate(pts: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    c, s = math.cos(angle), math.sin(angle)
    return pts @ np.array([[c, s], [-s, c]])


def _hole_shape(rng: np.random.Generator, kind: str) -> NDArray[np.float64]:
    """A hole centred at the origin, m, counter-clockwise."""
    if kind == "rectangle":
        w, h = _u(rng, 0.06, 0.2), _u(rng, 0.06, 0.2)
        pts = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
        return _rotate(pts, _u(rng, 0, np.pi))
    if kind == "circle":
        n, r = int(rng.integers(12, 17)), _u(rng, 0.04, 0.1)
        t = 2 * np.pi * np.arange(n) / n
        return np.column_stack([r * np.cos(t), r * np.sin(t)])
    length, r = _u(rng, 0.12, 0.3), _u(rng, 0.02, 0.04)  # slot: a stadium, 4 chords per end
    half = length / 2 - r
    t1 = np.linspace(-np.pi / 2, np.pi / 2, 5)
    t2 = t1 + np.pi
    right = np.column_stack([half + r * np.cos(t1), r * np.sin(t1)])
    left = np.column_stack([-half + r * np.cos(t2), r * np.sin(t2)])
    return _rotate(np.vstack([right, left]), _u(rng, 0, np.pi))


def _random_point(rng: np.random.Generator, region: BaseGeometry) -> tuple[float, float] | None:
    """A uniform point of ``region`` by rejection from its bounding box (20 tries)."""
    if region.is_empty:
        return None
    x0, y0, x1, y1 = region.bounds
    for _ in range(20):
        x, y = _u(rng, x0, x1), _u(rng, y0, y1)
        if region.contains(Point(x, y)):
            return x, y
    return None


def _holes(rng: np.random.Generator, outer: Polygon, n: int) -> tuple[list[str], list[m.Ring]]:
    inner = outer.buffer(-HOLE_CLEARANCE, join_style="mitre")
    kinds: list[str] = []
    rings: list[m.Ring] = []
    polys: list[Polygon] = []
    for _ in range(n):
        kind = HOLE_KINDS[int(rng.integers(len(HOLE_KINDS)))]
        shape = _hole_shape(rng, kind)
        for _try in range(20):
            c = _random_point(rng, inner)
            if c is None:
                break
            ring = _ring(shape + np.array(c))
            hp = Polygon(ring)
            if not hp.is_valid or not inner.contains(hp):
                continue
            if any(hp.distance(o) < HOLE_GAP for o in polys):
                continue
            kinds.append(kind)
            rings.append(ring)
            polys.append(hp)
            break
    return kinds, rings


# --- welds ----------------------------------------------------------------------------


def _chord(outer: Polygon, p: tuple[float, float], angle: float) -> LineString | None:
    """The piece of the line through ``p`` at ``angle`` that lies in ``outer`` and holds p."""
    d = np.array([math.cos(angle), math.sin(angle)]) * 10.0
    line = LineString([np.array(p) - d, np.array(p) + d])
    cut = outer.intersection(line)
    parts = list(cut.geoms) if isinstance(cut, MultiLineString) else [cut]
    for part in parts:
        if isinstance(part, LineString) and part.distance(Point(p)) < 1e-9:
            return part
    return None


def _weld_ends(x0: float, y0: float, x1: float, y1: float) -> m.Ring:
    """Weld ends on the outline, to 1e-10 m (inside the loader's 1e-9 m tolerance; drops
    the last-bit noise of the intersection, 0.41939999999999994 -> 0.4194)."""
    return ((round(x0, 10) + 0.0, round(y0, 10) + 0.0), (round(x1, 10) + 0.0, round(y1, 10) + 0.0))


def _welds(rng: np.random.Generator, outer: Polygon, holes: list[Polygon], n: int) -> list[m.Weld]:
    welds: list[m.Weld] = []
    lines: list[LineString] = []
    region = outer.buffer(-0.1)
    for _ in range(n):
        for _try in range(10):
            p = _random_point(rng, region)
            if p is None:
                break
            p = (_q(p[0]), _q(p[1]))
            angle = float(rng.choice([0.0, math.pi / 2, _u(rng, 0.0, math.pi)], p=[0.4, 0.4, 0.2]))
            seg = _chord(outer, p, angle)
            if seg is None or seg.length < WELD_MIN_LENGTH or len(seg.coords) != 2:
                continue
            if any(seg.distance(h) < WELD_HOLE_GAP for h in holes):
                continue
            if any(seg.distance(o) < WELD_GAP for o in lines):
                continue
            (x0, y0), (x1, y1) = seg.coords
            welds.append(
                m.Weld(
                    path=_weld_ends(x0, y0, x1, y1),
                    width=_q(_u(rng, 0.016, 0.024)),
                    cap_height=_q(_u(rng, 0.0015, 0.0025)),
                    root_height=_q(_u(rng, 0.00075, 0.00125)),
                )
            )
            lines.append(seg)
            break
    if len(welds) < n:
        raise _Reject("no room for the welds")
    return welds


# --- paths ----------------------------------------------------------------------------


def _boustrophedon(rng: np.random.Generator, free: BaseGeometry) -> list[tuple[float, float]]:
    """Lanes across the free region, 20-35 cm apart, joined end to end by a straight leg
    or a dog-leg that stays in the free region (a lane that cannot be joined is skipped)."""
    vertical = bool(rng.random() < 0.5)
    lane = _u(rng, 0.2, 0.35)
    x0, y0, x1, y1 = free.bounds
    if vertical:
        x0, y0, x1, y1 = y0, x0, y1, x1
    span = y1 - y0
    k = max(1, int(span // lane) + 1)
    offsets = y0 + (span - (k - 1) * lane) / 2 + lane * np.arange(k)
    path: list[tuple[float, float]] = []
    for off in offsets:
        a, b = (off, x0 - 1.0), (off, x1 + 1.0)
        if not vertical:
            a, b = (x0 - 1.0, off), (x1 + 1.0, off)
        cut = free.intersection(LineString([a, b]))
        pieces = [g for g in getattr(cut, "geoms", [cut]) if isinstance(g, LineString)]
        pieces = [g for g in pieces if g.length > 0.05]
        if not pieces:
            continue
        last = Point(path[-1]) if path else None
        pieces.sort(key=lambda g: g.distance(last) if last is not None else -g.length)
        for g in pieces:
            s, e = (tuple(c) for c in g.coords)
            if path and math.dist(path[-1], e) < math.dist(path[-1], s):
                s, e = e, s  # start from the end nearer the last lane's end
            s, e = (_q(s[0]), _q(s[1])), (_q(e[0]), _q(e[1]))
            if s == e or not free.covers(LineString([s, e])):
                continue
            join = _join(free, path[-1], s) if path else []
            if join is None:
                continue
            path += [*join, s, e] if not path or path[-1] != s else [e]
            break
    return path


def _join(
    free: BaseGeometry, a: tuple[float, float], b: tuple[float, float]
) -> list[tuple[float, float]] | None:
    """Waypoints strictly between ``a`` and ``b`` that keep the legs a -> ... -> b in the
    free region: none (a straight leg), one corner (an axis-parallel dog-leg), or None."""
    if a == b or free.covers(LineString([a, b])):
        return []
    for c in ((a[0], b[1]), (b[0], a[1])):
        if c not in (a, b) and free.covers(LineString([a, c, b])):
            return [c]
    return None


def _random_walk(rng: np.random.Generator, free: BaseGeometry) -> list[tuple[float, float]]:
    """Straight legs of 0.15-0.7 m in random directions inside the free region."""
    start = _random_point(rng, free)
    if start is None:
        return []
    path = [(_q(start[0]), _q(start[1]))]
    target = _u(rng, 3.0, 6.0)
    length = 0.0
    for _ in range(200):
        if length >= target:
            break
        ang, d = _u(rng, 0, 2 * np.pi), _u(rng, 0.15, 0.7)
        x, y = path[-1]
        q = (_q(x + d * math.cos(ang)), _q(y + d * math.sin(ang)))
        if q != path[-1] and free.covers(LineString([path[-1], q])):
            path.append(q)
            length += math.dist(path[-2], q)
    return path


def _path(
    rng: np.random.Generator, plate: Polygon, clearance: float, kind: str
) -> tuple[str, list[tuple[float, float]], float]:
    free = plate.buffer(-(clearance + FREE_MARGIN))
    if free.is_empty:
        raise _Reject("no free region")
    pts = _boustrophedon(rng, free) if kind == "boustrophedon" else _random_walk(rng, free)
    if len(pts) < 2:
        raise _Reject("no path")
    line = LineString(pts)
    if not free.covers(line):
        raise _Reject("path leaves the free region")
    coverage = line.buffer(COVER_RADIUS).intersection(plate).area / plate.area
    if coverage < MIN_COVERAGE:
        raise _Reject("path covers too little")
    return kind, pts, coverage


def _step(rng: np.random.Generator, length: float) -> float:
    """The drawn step, lengthened to the next cm where the path would make too many
    poses; rejected beyond 5 cm."""
    step = float(rng.choice(STEPS))
    while length / step + 2 > MAX_POSES:
        step = round(step + 0.01, 2)
        if step > max(STEPS) + 1e-9:
            raise _Reject("path too long for the pose budget")
    return step


# --- levels ---------------------------------------------------------------------------


def _errors(rng: np.random.Generator) -> m.Errors:
    if rng.random() < 0.5:
        return m.Errors()
    kw = {k: round(_u(rng, 0.0, hi), 6) for k, hi in ERROR_LEVELS.items()}
    for k in ("velocity_error", "temperature_offset", "odometry_scale"):
        kw[k] = round(kw[k] * float(rng.choice([-1.0, 1.0])), 6)
    coherent = round(_u(rng, -45.0, -35.0), 1) if rng.random() < 0.5 else 0.0
    return m.Errors(**kw, coherent_noise_db=coherent)


def _arrangements(rng: np.random.Generator) -> tuple[float, ...]:
    i = int(rng.choice(len(ARRANGEMENTS), p=[p for _, p in ARRANGEMENTS]))
    return ARRANGEMENTS[i][0]


# --- one draw -------------------------------------------------------------------------


def _families(seed: int) -> tuple[str, str, int, int]:
    """Outline kind, path kind, number of holes and of welds of ``seed``, drawn once (not
    per attempt), so a family that is rejected more often is not drawn less often."""
    rng = np.random.default_rng([GENERATOR_VERSION, seed])
    outline = OUTLINE_KINDS[int(rng.integers(len(OUTLINE_KINDS)))]
    path = PATH_KINDS[int(rng.integers(len(PATH_KINDS)))]
    n_holes = int(rng.choice(4, p=HOLE_COUNT_P))
    n_welds = int(rng.choice(3, p=WELD_COUNT_P))
    return outline, path, n_holes, n_welds


def _draw(seed: int, attempt: int) -> tuple[m.Scenario, dict[str, Any]]:
    rng = np.random.default_rng([GENERATOR_VERSION, seed, 1 + attempt])
    outline_family, path_family, n_holes, n_welds = _families(seed)
    fewer = attempt // FEWER_EVERY  # a plate with no room for them gets fewer
    n_holes, n_welds = max(0, n_holes - fewer), max(0, n_welds - fewer)
    outline_kind, outline, cuts = _outline(rng, outline_family)
    outer = Polygon(outline)
    hole_kinds, holes = _holes(rng, outer, n_holes)
    hole_polys = [Polygon(h) for h in holes]
    welds = _welds(rng, outer, hole_polys, n_welds)
    template_name = "emat25" if rng.random() < 0.6 else "emat22"
    tpl = TEMPLATES[template_name]
    clearance = max(PATH_CLEARANCE, tpl["dead_zone"] * MATERIAL.shear_velocity / 2 + 0.03)
    plate_poly = Polygon(outline, holes)
    path_kind, path, coverage = _path(rng, plate_poly, clearance, path_family)
    length = LineString(path).length
    step = _step(rng, length)
    heading: float | str = 0.0 if rng.random() < 0.8 else "along-path"
    x0, y0, x1, y1 = outer.bounds
    diagonal = math.hypot(x1 - x0, y1 - y0)
    duration = round(2 * diagonal / MATERIAL.shear_velocity + RECORD_MARGIN, 5)
    snr = round(_u(rng, *SNR_DB) * 2) / 2
    errors = _errors(rng)
    robot = m.Robot(path=tuple(path), arrangements_deg=_arrangements(rng),
                    heading_deg=heading, step=step)  # fmt: skip
    n_poses = len(robot_poses(robot))
    if n_poses > MAX_POSES:
        raise _Reject("too many poses")
    sid = plate_id(seed)
    features: dict[str, Any] = {
        "outline": outline_kind,
        "holes": hole_kinds,
        "welds": len(welds),
        "cut": bool(cuts),
        "path": path_kind,
        "template": template_name,
        "n_poses": n_poses,
        "arrangements_deg": list(robot.arrangements_deg),
        "heading": heading,
        "snr_db": snr,
        "errors": errors != m.Errors(),
        "coverage": round(coverage, 4),
        "size_m": [round(x1 - x0, 4), round(y1 - y0, 4)],
    }
    description = (
        textwrap.fill(
            f"Generated by scenarios.generate (generator version {GENERATOR_VERSION}, seed "
            f"{seed}): a {outline_kind} outline {x1 - x0:.3f} x {y1 - y0:.3f} m, "
            f"{len(holes)} hole(s) {', '.join(hole_kinds) or ''}".rstrip()
            + f", {len(welds)} weld(s), a {path_kind} path of {n_poses} poses every "
            f"{step * 100:g} cm, {template_name} transducer, SNR {snr:g} dB, "
            f"{'with' if features['errors'] else 'no'} error sources.",
            width=88,
        )
        + "\n"
    )
    s = m.Scenario(
        id=sid,
        title=f"Generated plate {seed} ({outline_kind}, generator v{GENERATOR_VERSION})",
        description=description,
        material=MATERIAL,
        plate=m.Plate(thickness=THICKNESS, outline=outline, holes=tuple(holes), cut_edges=cuts),
        welds=tuple(welds),
        transducer=tpl["transducer"],
        excitation=tpl["excitation"],
        acquisition=m.Acquisition(
            sample_rate=10e6,
            duration=duration,
            dead_zone=tpl["dead_zone"],
            bits=0,
            modes=("SH0",),
            max_order=2,
        ),  # fmt: skip
        noise=m.Noise(snr_db=snr),
        robot=robot,
        mapping=m.Mapping(
            echoes_per_direction=tpl["echoes_per_direction"],
            threshold_db=-20.0,
            z_max=3.0,
            resolution=0.001,
        ),  # fmt: skip
        errors=errors,
    )
    return s, features


def generate(seed: int) -> GeneratedPlate:
    """The plate of ``seed`` (a non-negative integer) for :data:`GENERATOR_VERSION`.

    Raises
    ------
    ValueError
        ``seed`` is negative.
    GenerationError
        No valid draw in :data:`MAX_ATTEMPTS` attempts (not reached for any tested seed).
    """
    if seed < 0:
        raise ValueError(f"seed must be non-negative, got {seed}")
    for attempt in range(MAX_ATTEMPTS):
        try:
            s, features = _draw(seed, attempt)
            text = to_toml(s)
            with warnings.catch_warnings():
                warnings.simplefilter("error", ScenarioWarning)
                back = loads(text, source=f"<generated {s.id}>")
        except (_Reject, ScenarioError, ScenarioWarning):
            continue
        features["attempt"] = attempt
        return GeneratedPlate(seed=seed, scenario=back, toml=text, features=features)
    raise GenerationError(f"no valid plate for seed {seed} in {MAX_ATTEMPTS} attempts")
