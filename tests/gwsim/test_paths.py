"""Tests of gwsim.paths against outside truths.

- closed-form image sources of a rectangle (images at (+-x + 2mW, +-y + 2nH));
- a brute-force enumerator (tests/gwsim/brute_paths.py: every reflector sequence, legs
  checked with shapely) on seeded random polygons with holes and welds;
- pyroomacoustics' image-source model (libroom) on the same rectangle;
- hand-built cases for occlusion, the wetted-side rule, welds and diffraction.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon

import scenarios
from gwsim.paths import PathGeometry, RayPath, trace_paths

sys.path.insert(0, str(Path(__file__).parent))
from brute_paths import brute_paths  # noqa: E402

LENGTH_TOL = 1e-9  # m: same paths, computed by different arithmetic
W, H = 2.0, 1.0
RECT = [(0.0, 0.0), (W, 0.0), (W, H), (0.0, H)]
HOLE = [(0.9, 0.4), (1.1, 0.4), (1.1, 0.6), (0.9, 0.6)]
L_PLATE = [(0.0, 0.0), (2.0, 0.0), (2.0, 0.5), (1.0, 0.5), (1.0, 1.0), (0.0, 1.0)]


def _lengths(paths: list[RayPath], kind: str | None = None) -> np.ndarray:
    return np.sort([p.length for p in paths if kind is None or p.kind == kind])


def _rect_images(x: float, y: float, order: int) -> list[tuple[int, np.ndarray]]:
    """Closed-form rectangle images: index i along x is x + iW (i even), -x + (i+1)W (odd),
    likewise along y; the image has |i| + |j| reflections (Allen & Berkley 1979)."""

    def coord(c: float, i: int, size: float) -> float:
        return c + i * size if i % 2 == 0 else -c + (i + 1) * size

    out = []
    for i in range(-order, order + 1):
        for j in range(-order, order + 1):
            if abs(i) + abs(j) <= order:
                out.append((abs(i) + abs(j), np.array([coord(x, i, W), coord(y, j, H)])))
    return out


def test_rectangle_first_order_closed_form() -> None:
    """The four first-order images of a point in a W x H rectangle are (-x, y),
    (2W - x, y), (x, -y), (x, 2H - y); each path length is |image - receiver|."""
    g = PathGeometry.from_polygon(RECT)
    s, r = np.array([0.3, 0.4]), np.array([1.7, 0.8])
    paths = trace_paths(g, s, r[None], max_order=1, max_length=np.inf, diffraction=False)[0]
    images = [(-s[0], s[1]), (2 * W - s[0], s[1]), (s[0], -s[1]), (s[0], 2 * H - s[1])]
    expect = np.sort([np.hypot(*(np.array(im) - r)) for im in images])
    np.testing.assert_allclose(_lengths(paths, "reflection"), expect, atol=LENGTH_TOL, rtol=0)
    assert [p.length for p in paths if p.kind == "direct"] == [pytest.approx(np.hypot(*(r - s)))]
    # wall ids: 0 bottom, 1 right, 2 top, 3 left (outline counter-clockwise)
    by_wall = {p.reflectors[0]: p for p in paths if p.kind == "reflection"}
    assert by_wall[3].length == pytest.approx(np.hypot(r[0] + s[0], r[1] - s[1]), abs=1e-12)
    assert by_wall[3].incidence[0] == pytest.approx(math.atan2(r[1] - s[1], r[0] + s[0]))


@pytest.mark.parametrize("order", [2, 5])
def test_rectangle_all_orders_closed_form(order: int) -> None:
    """Every closed-form image up to the order is a valid path in a rectangle, none else."""
    g = PathGeometry.from_polygon(RECT)
    s, r = np.array([0.37, 0.61]), np.array([1.46, 0.23])
    paths = trace_paths(g, s, r[None], max_order=order, max_length=np.inf, diffraction=False)[0]
    for k in range(order + 1):
        expect = np.sort(
            [np.linalg.norm(im - r) for o, im in _rect_images(s[0], s[1], order) if o == k]
        )
        got = np.sort([p.length for p in paths if p.order == k])
        np.testing.assert_allclose(got, expect, atol=LENGTH_TOL, rtol=0)


def test_angles_of_a_reflection() -> None:
    """Departure and arrival follow the unfolded line (image -> receiver)."""
    g = PathGeometry.from_polygon(RECT)
    s, r = np.array([0.5, 0.5]), np.array([1.5, 0.5])
    paths = trace_paths(g, s, r[None], max_order=1, max_length=np.inf)[0]
    bottom = next(p for p in paths if p.reflectors == (0,))
    assert bottom.departure == pytest.approx(-math.pi / 4)
    assert bottom.arrival == pytest.approx(math.pi / 4)
    assert bottom.incidence == (pytest.approx(math.pi / 4),)
    assert bottom.weld_reflections == (False,)


def _random_plate(rng: np.random.Generator):
    """A star-shaped outline (often non-convex) with 0-2 polygonal holes and 0-1 weld."""
    while True:
        k = int(rng.integers(4, 8))
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        rad = rng.uniform(0.5, 1.0, k)
        outline = [
            (float(1 + r * np.cos(a)), float(1 + r * np.sin(a)))
            for a, r in zip(ang, rad, strict=True)
        ]
        outer = Polygon(outline)
        if not outer.is_valid or outer.area < 0.5:
            continue
        holes: list[list[tuple[float, float]]] = []
        for _ in range(int(rng.integers(0, 3))):
            c = rng.uniform(0.4, 1.6, 2)
            m = int(rng.integers(3, 6))
            a = np.sort(rng.uniform(0, 2 * np.pi, m))
            rr = rng.uniform(0.05, 0.15, m)
            ring = [
                (float(c[0] + r * np.cos(t)), float(c[1] + r * np.sin(t)))
                for t, r in zip(a, rr, strict=True)
            ]
            hp = Polygon(ring)
            if (
                hp.is_valid
                and outer.buffer(-0.03).contains(hp)
                and all(Polygon(h).distance(hp) > 0.03 for h in holes)
            ):
                holes.append(ring)
        plate = Polygon(outline, holes)
        welds: list[list[tuple[float, float]]] = []
        if rng.random() < 0.5:
            for _ in range(20):
                a, b = rng.uniform(0.2, 1.8, (2, 2))
                line = shapely.LineString([a, b])
                if line.length > 0.3 and plate.buffer(-0.01).contains(line):
                    welds.append([tuple(a), tuple(b)])
                    break
        return outline, holes, welds, plate


def _random_points(rng: np.random.Generator, plate: Polygon, k: int) -> np.ndarray:
    inner = plate.buffer(-0.02)
    pts: list[np.ndarray] = []
    x0, y0, x1, y1 = plate.bounds
    while len(pts) < k:
        p = rng.uniform([x0, y0], [x1, y1])
        if inner.contains(Point(p)):
            pts.append(p)
    return np.array(pts)


def _key(kind: str, refs: tuple[int, ...], crossings: tuple[int, ...]):
    return (kind, refs, crossings)


@pytest.mark.parametrize("seed", range(12))
def test_against_brute_force_random_polygons(seed: int) -> None:
    """Same set of (kind, reflector sequence, weld crossings, length) as the brute force."""
    rng = np.random.default_rng(seed)
    outline, holes, welds, plate = _random_plate(rng)
    g = PathGeometry.from_polygon(outline, holes, welds)
    s = scenarios.Scenario(
        id="random-v1",
        plate=scenarios.Plate(outline=tuple(outline), holes=tuple(tuple(h) for h in holes)),
        robot=scenarios.Robot(path=((0.0, 0.0),)),
        welds=tuple(scenarios.Weld(path=tuple(w)) for w in welds),
    )
    refl = scenarios.reflectors(s)
    poly = scenarios.plate_polygon(s.plate)
    pts = _random_points(rng, plate, 3)
    order = 3 if len(refl) <= 10 else 2
    max_length = float(rng.uniform(3.0, 8.0))
    fast = trace_paths(g, pts[0], pts[1:], max_order=order, max_length=max_length)
    slow = brute_paths(refl, poly, pts[0], pts[1:], max_order=order, max_length=max_length)
    for f, b in zip(fast, slow, strict=True):
        fk = {_key(p.kind, p.reflectors, tuple(c[0] for c in p.crossings)): p.length for p in f}
        bk = {_key(p.kind, p.reflectors, p.crossings): p.length for p in b}
        assert len(fk) == len(f), "duplicate paths"
        assert set(fk) == set(bk)
        for k, length in fk.items():
            assert abs(length - bk[k]) < LENGTH_TOL, k


def test_against_brute_force_fea_plate() -> None:
    """The paper's FEA plate (hole and cut) at order 3, several poses."""
    s = scenarios.load("paper-fea-plate-v1")
    g = PathGeometry.from_scenario(s)
    refl = scenarios.reflectors(s)
    poly = scenarios.plate_polygon(s.plate)
    rng = np.random.default_rng(7)
    for _ in range(2):
        pts = _random_points(rng, poly, 3)
        fast = trace_paths(g, pts[0], pts[1:], max_order=3, max_length=6.4)
        slow = brute_paths(refl, poly, pts[0], pts[1:], max_order=3, max_length=6.4)
        for f, b in zip(fast, slow, strict=True):
            assert sorted((p.kind, p.reflectors) for p in f) == sorted(
                (p.kind, p.reflectors) for p in b
            )
            np.testing.assert_allclose(
                [p.length for p in sorted(f, key=lambda p: (p.kind, p.reflectors))],
                [p.length for p in sorted(b, key=lambda p: (p.kind, p.reflectors))],
                atol=LENGTH_TOL,
                rtol=0,
            )


def test_hole_occludes() -> None:
    """Hand case: a square hole between source and receiver on y = 0.5 blocks the direct
    path and the left/right wall reflections (whose legs run along y = 0.5 through the
    hole), but not the bottom/top reflections, which pass beside it."""
    g = PathGeometry.from_polygon(RECT, [HOLE])
    s, r = np.array([0.5, 0.5]), np.array([1.5, 0.5])
    paths = trace_paths(g, s, r[None], max_order=1, max_length=np.inf, diffraction=False)[0]
    assert {p.reflectors for p in paths} == {(0,), (2,)}
    open_plate = PathGeometry.from_polygon(RECT)
    paths = trace_paths(open_plate, s, r[None], max_order=1, max_length=np.inf)[0]
    assert {p.reflectors for p in paths} == {(), (0,), (1,), (2,), (3,)}


def test_wetted_side_rule() -> None:
    """No reflection from a hole's inside face: with source and receiver left of the
    hole, the hole's right face (x = 1.1, facing +x) is never hit at first order, while
    its left face (facing the source) is."""
    g = PathGeometry.from_polygon(RECT, [HOLE])
    faces = {
        tuple(np.round(g.segments[i], 6)): int(g.ids[i])
        for i in range(len(g))
        if g.kinds[i] == "hole"
    }
    right = next(i for k, i in faces.items() if k[0] == k[2] == 1.1)
    left = next(i for k, i in faces.items() if k[0] == k[2] == 0.9)
    s, r = np.array([0.3, 0.45]), np.array([0.5, 0.55])
    paths = trace_paths(g, s, r[None], max_order=1, max_length=np.inf)[0]
    refs = {p.reflectors for p in paths}
    assert (left,) in refs
    assert (right,) not in refs
    # the outer walls' wetted side is inward: a source outside the plate sees nothing
    out = trace_paths(g, np.array([-0.5, 0.5]), r[None], max_order=2, max_length=np.inf)[0]
    assert out == []


def test_weld_crossing_and_reflection() -> None:
    """A weld across the plate at x = 1: the direct path crosses it at normal incidence;
    the weld reflects like a mirror at x = 1 (image (2 - x, y)) from either side."""
    g = PathGeometry.from_polygon(RECT, welds=[[(1.0, 0.0), (1.0, 1.0)]])
    weld = int(g.ids[np.flatnonzero(g.is_weld)[0]])
    s = np.array([0.5, 0.5])
    rx = np.array([[1.5, 0.5], [0.6, 0.3]])
    across, same = trace_paths(g, s, rx, max_order=1, max_length=np.inf, diffraction=False)
    direct = next(p for p in across if p.kind == "direct")
    assert direct.crossings == ((weld, pytest.approx(0.0)),)
    assert all(weld not in p.reflectors for p in across)  # receiver behind the weld
    refl = next(p for p in same if p.reflectors == (weld,))
    assert refl.weld_reflections == (True,)
    assert refl.length == pytest.approx(np.hypot(1.5 - 0.6, 0.5 - 0.3), abs=1e-12)
    assert refl.crossings == ()
    # right-wall reflection from the left half crosses the weld twice
    wall = next(p for p in same if p.reflectors == (1,))
    assert [c[0] for c in wall.crossings] == [weld, weld]
    # and a source on the right side reflects from the other face
    other = trace_paths(
        g, np.array([1.5, 0.5]), np.array([[1.4, 0.7]]), max_order=1, max_length=np.inf
    )[0]
    assert any(p.reflectors == (weld,) for p in other)


def test_diffraction_vertices_and_angles() -> None:
    """Hole corners (interior angle 270 deg, n = 1.5) and the L-plate's re-entrant corner
    diffract; the convex outer corners of a rectangle do not."""
    g = PathGeometry.from_polygon(RECT, [HOLE])
    assert sorted(map(tuple, g.vertices.tolist())) == sorted(HOLE)
    np.testing.assert_allclose(g.vertex_wedge_n, 1.5)
    assert len(PathGeometry.from_polygon(RECT).vertices) == 0
    gl = PathGeometry.from_polygon(L_PLATE)
    assert gl.vertices.tolist() == [[1.0, 0.5]]

    s, r = np.array([0.5, 0.5]), np.array([1.5, 0.2])
    paths = trace_paths(g, s, r[None], max_order=0, max_length=np.inf)[0]
    diff = [p for p in paths if p.kind == "diffraction"]
    assert len(diff) == 1  # only (0.9, 0.4) is seen by both
    p = diff[0]
    v = np.array([0.9, 0.4])
    assert p.length == pytest.approx(np.linalg.norm(v - s) + np.linalg.norm(r - v))
    assert p.order == 0 and p.diffraction is not None and p.conversion is None
    w = p.diffraction
    phi_in, phi_out, n, r_in, r_out = w.phi_in, w.phi_out, w.wedge_n, w.r_in, w.r_out
    # the hole ring runs clockwise, ... -> (0.9, 0.4) -> (0.9, 0.6) -> ..., so at this
    # vertex the 0-face (leaving) points +y; angles run counter-clockwise from it.
    a_s = math.atan2(s[1] - v[1], s[0] - v[0])
    a_r = math.atan2(r[1] - v[1], r[0] - v[0])
    assert phi_in == pytest.approx((a_s - math.pi / 2) % (2 * math.pi))
    assert phi_out == pytest.approx((a_r - math.pi / 2) % (2 * math.pi))
    assert 0 < phi_in < 1.5 * math.pi and 0 < phi_out < 1.5 * math.pi
    assert n == 1.5 and r_in == pytest.approx(np.linalg.norm(v - s))
    assert r_out == pytest.approx(np.linalg.norm(r - v))
    assert p.departure == pytest.approx(math.atan2(v[1] - s[1], v[0] - s[0]))
    assert p.arrival == pytest.approx(math.atan2(r[1] - v[1], r[0] - v[0]))
    # no diffraction at all without holes or re-entrant corners
    none = trace_paths(PathGeometry.from_polygon(RECT), s, r[None], max_order=0, max_length=np.inf)[
        0
    ]
    assert [p.kind for p in none] == ["direct"]


def test_records_match_kind() -> None:
    """Each path carries the record of its kind and no other: a Diffraction for the
    vertex paths, a Conversion for the converted ones (immutable), none otherwise."""
    import dataclasses
    import typing

    from gwsim.paths import Conversion, Diffraction, PathKind

    g = PathGeometry.from_polygon(RECT, holes=[HOLE])
    s, r = np.array([0.5, 0.5]), np.array([[1.5, 0.2], [0.3, 0.8]])
    out = trace_paths(g, s, r, max_order=2, max_length=np.inf, s0_ratio=1.7)
    paths = [p for pr in out for p in pr]
    assert {p.kind for p in paths} == set(typing.get_args(PathKind))
    for p in paths:
        assert isinstance(p.diffraction, Diffraction) == (p.kind == "diffraction")
        assert isinstance(p.conversion, Conversion) == (p.kind == "conversion")
    w = next(p.diffraction for p in paths if p.diffraction is not None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        w.wedge_n = 2.0  # type: ignore[misc]


def test_l_plate_shadow() -> None:
    """In the L-plate the re-entrant corner hides the upper-left arm from the right arm:
    no direct path, but a diffraction path via (1, 0.5)."""
    g = PathGeometry.from_polygon(L_PLATE)
    s, r = np.array([0.5, 0.9]), np.array([1.8, 0.3])
    paths = trace_paths(g, s, r[None], max_order=1, max_length=np.inf)[0]
    kinds = [p.kind for p in paths]
    assert "direct" not in kinds
    assert kinds.count("diffraction") == 1


@pytest.mark.parametrize("order", [1, 2, 3])
def test_pyroomacoustics_rectangle(order: int) -> None:
    """pyroomacoustics' image-source model (libroom) gives the same visible image set.

    libroom works in float32, so the positions are dyadic (exact in float32) and the
    images it returns are then exact too."""
    pra = pytest.importorskip("pyroomacoustics")
    s, r = np.array([0.3125, 0.71875]), np.array([1.625, 0.265625])
    room = pra.Room.from_corners(np.array(RECT).T, fs=16000, max_order=order)
    room.add_source(s.tolist())
    room.add_microphone(r.tolist())
    room.image_source_model()
    src = room.sources[0]
    vis = room.visibility[0][0].astype(bool)
    expect = np.sort(np.linalg.norm(src.images[:, vis].T - r, axis=1))
    g = PathGeometry.from_polygon(RECT)
    paths = trace_paths(g, s, r[None], max_order=order, max_length=np.inf, diffraction=False)[0]
    np.testing.assert_allclose(_lengths(paths), expect, atol=LENGTH_TOL, rtol=0)


def test_max_length_and_order_limits() -> None:
    """max_length drops long paths, max_order bounds the order; both exactly."""
    g = PathGeometry.from_scenario(scenarios.load("paper-fea-plate-v1"))
    s, r = np.array([0.3, 0.3]), np.array([[0.35, 0.34], [0.25, 0.34]])
    full = trace_paths(g, s, r, max_order=3, max_length=6.4)
    short = trace_paths(g, s, r, max_order=3, max_length=2.0)
    for f, sh in zip(full, short, strict=True):
        assert max(p.order for p in f) <= 3 and max(p.length for p in f) <= 6.4
        assert [(p.reflectors, p.kind) for p in sh] == [
            (p.reflectors, p.kind) for p in f if p.length <= 2.0
        ]


def test_bad_input() -> None:
    g = PathGeometry.from_polygon(RECT)
    with pytest.raises(ValueError, match="max_order"):
        trace_paths(g, np.zeros(2), np.ones((1, 2)), max_order=-1, max_length=1.0)
    with pytest.raises(ValueError, match="max_length"):
        trace_paths(g, np.zeros(2), np.ones((1, 2)), max_order=1, max_length=0.0)
