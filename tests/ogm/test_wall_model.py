"""The specular-wall model (ogm.wall_model) and the echo labels (ogm.echo_labels).

Truths used: the closed-form image-source echoes of tests/ogm/synth.py (a rectangle's
walls, first order), the image-source range of a third-order reverberation between two
parallel reflectors (``2 a + b``), and the bistatic geometry of two equal-range walls on
both sides of the transducer (docs/mapping.md, section 1).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import synth

import ogm
from ogm import echo_labels as lab
from ogm.echoes import EchoTable, _pair
from ogm.grid import occupancy_masks
from ogm.params import MappingParams

RECT = (0.0, 0.0, 1.2, 1.0)


def _seg_dist(px: np.ndarray, py: np.ndarray, seg: tuple[float, float, float, float]) -> np.ndarray:
    x0, y0, x1, y1 = seg
    ab = np.array([x1 - x0, y1 - y0])
    u = np.clip(((px - x0) * ab[0] + (py - y0) * ab[1]) / float(ab @ ab), 0, 1)
    return np.hypot(px - (x0 + u * ab[0]), py - (y0 + u * ab[1]))


@pytest.fixture(scope="module")
def rect_map(tmp_path_factory):
    """A noise-free rectangle seen along a straight path y = 0.3 m (x 0.2 - 0.9 m)."""
    xs = np.arange(0.2, 0.9001, 0.02)
    poses = np.column_stack([xs, np.full(xs.size, 0.3), np.zeros(xs.size)])
    path = synth.write_dataset(
        tmp_path_factory.mktemp("wall") / "rect.h5", poses, rect=RECT,
        arrangements=(0.0, math.pi / 2), duration=1.6e-3,
    )  # fmt: skip
    ds = ogm.read_dataset(path)
    return ds, ogm.build_map(ds)


def test_rectangle_gives_its_four_walls(rect_map) -> None:
    """Issue 16: the four walls come out as four segments within 2 mm and 1 deg of the
    truth, and no occupied cell lies farther than 5 mm from a wall."""
    ds, m = rect_map
    x0, y0, x1, y1 = RECT
    truth = [(x0, y0, x1, y0), (x1, y0, x1, y1), (x0, y1, x1, y1), (x0, y0, x0, y1)]
    seg = m.walls.segments
    assert len(seg) == 4
    for t in truth:
        t_ang = math.atan2(t[3] - t[1], t[2] - t[0])
        best = None
        for s in seg:
            ang = math.atan2(s[3] - s[1], s[2] - s[0])
            d_ang = abs((ang - t_ang + math.pi / 2) % math.pi - math.pi / 2)
            off = _seg_dist(np.array([s[0], s[2]]), np.array([s[1], s[3]]), t).max()
            if best is None or off < best[0]:
                best = (off, d_ang)
        assert best is not None
        assert best[0] <= 2e-3, (t, best)
        assert best[1] <= math.radians(1.0), (t, best)
    occ, _ = occupancy_masks(m.log_odds)
    iy, ix = np.nonzero(occ)
    cx, cy = m.grid.index_to_world(iy, ix)
    d = np.min([_seg_dist(cx, cy, t) for t in truth], axis=0)
    assert occ.sum() > 1000
    assert d.max() <= 5e-3


def test_rectangle_echoes_are_labelled_walls(rect_map) -> None:
    """First-order echoes only (synth.py writes no multiples): every echo in range
    supports a wall, none is called a multiple."""
    _, m = rect_map
    labels = m.echoes.label
    assert np.mean(labels == lab.WALL) > 0.95
    assert not np.any(labels == lab.MULTIPLE)


def _table(rows: list[tuple[int, int, float]], x: np.ndarray) -> EchoTable:
    """An echo table of (pose, direction, range m) rows; beam +y forward (theta pi/2),
    generator at (x[pose], 0.3)."""
    pose = np.array([r[0] for r in rows], dtype=np.int32)
    direction = np.array([r[1] for r in rows], dtype=np.int8)
    n = len(rows)
    return EchoTable(
        pose=pose, arrangement=np.zeros(n, np.int32), direction=direction,
        range=np.array([r[2] for r in rows]), amplitude=np.ones(n), t1=np.zeros(n),
        t2=np.zeros(n), snr_db=np.full(n, 40.0), x=x[pose], y=np.full(n, 0.3),
        theta=np.where(direction > 0, math.pi / 2, -math.pi / 2),
    )  # fmt: skip


def test_third_order_reverberation_is_a_multiple_and_paints_nothing(rect_map) -> None:
    """A hole side a = 0.25 m ahead and the plate edge b = 0.3 m behind, parallel to the
    path: the path hole -> edge -> hole through the robot's own position has the image
    range 2 a + b = 0.8 m, heard from ahead (closed form). It is labelled a multiple and
    no occupied cell lies on its range arc (the ghost line y = 0.3 + 0.8)."""
    ds, _ = rect_map
    x = ds.pose[:, 0]
    a, b = 0.25, 0.30
    rows = []
    for k in range(x.size):
        rows += [(k, 1, a), (k, -1, b), (k, 1, 2 * a + b + 1e-4 * math.sin(k))]
    table = _table(rows, x)
    labels = lab.label_multiples(table, 0.005, 3.0)
    ghost = np.isclose(table.range, 2 * a + b, atol=1e-3)
    assert np.all(labels[ghost] == lab.MULTIPLE)
    assert np.all(labels[~ghost] == lab.UNEXPLAINED)  # first-order candidates
    m = ogm.build_map(ds, MappingParams.from_dataset(ds), echoes=_remap_arrangement(table, ds))
    assert np.all(m.echoes.label[ghost] == lab.MULTIPLE)
    occ, _ = occupancy_masks(m.log_odds)
    iy, ix = np.nonzero(occ)
    _, cy = m.grid.index_to_world(iy, ix)
    assert occ.sum() > 0  # the two first-order walls are mapped
    assert not np.any(np.abs(cy - (0.3 + 2 * a + b)) <= 5e-3)
    assert np.any(np.abs(cy - (0.3 + a)) <= 2e-3) and np.any(np.abs(cy - (0.3 - b)) <= 2e-3)


def _remap_arrangement(table: EchoTable, ds: ogm.Dataset) -> EchoTable:
    """Put the hand-built +y beam on the dataset's 90 deg arrangement (index 1)."""
    assert math.isclose(float(ds.arrangement[1]), math.pi / 2)
    return dataclasses.replace(table, arrangement=np.ones(len(table), np.int32))


def test_simultaneous_peaks_are_one_echo_on_each_side() -> None:
    """Walls at the same range z on both sides: both receivers hear the sum at the same
    mean time; with two_sided the pair gives a forward and a backward echo at z (closed
    form: mean of the two bistatic path lengths), without it nothing."""
    z, c = 0.25, synth.C
    r1, r2 = synth.RECEIVERS
    fwd = math.hypot(2 * z - r1[0], r1[1]) / c  # R1 from the forward wall's image
    bwd = math.hypot(2 * z + r1[0], r1[1]) / c  # R1 from the backward wall's image
    t = np.array([0.5 * (fwd + bwd)])
    amp = np.array([1.0])
    args = (t, amp, t.copy(), amp.copy(), c, r1, r2, 20e-6, 0.05e-6)
    assert _pair(*args) == []
    got = _pair(*args, two_sided=True)
    assert sorted(g[0] for g in got) == [-1, 1]
    for g in got:
        assert g[1] == pytest.approx(z, abs=1e-3)


def test_cone_model_has_labels_but_no_two_sided_echoes(rect_map) -> None:
    """--model cone resolves two_sided to False (its echoes as before); its echoes carry
    the wall model's labels all the same."""
    ds, _ = rect_map
    p = MappingParams.from_dataset(ds, model="cone").resolved(ds)
    assert p.two_sided is False
    m = ogm.build_map(ds, p)
    assert m.echoes.label.dtype == np.int8 and np.all(m.echoes.label >= 0)


def test_weak_echo_just_before_a_stronger_one_is_converted(rect_map) -> None:
    """A corner's SH0 -> S0 -> SH0 echo leads the corner's own echo by 9-23 us and is
    about 13 dB weaker (docs/physics.md 4a): an echo 20 mm (12.5 us two-way at 3200
    m/s) before one 5x stronger on the same beam is labelled converted; 100 mm before
    (62 us, over CONVERTED_LEAD) or before a weaker one, it is a first-order candidate."""
    ds, _ = rect_map
    x = ds.pose[:, 0]
    rows = [(0, 1, 0.40), (0, 1, 0.42), (1, 1, 0.40), (1, 1, 0.50), (2, 1, 0.40), (2, 1, 0.42)]
    table = _table(rows, x)
    amp = np.array([0.2, 1.0, 0.2, 1.0, 1.0, 0.2])
    table = dataclasses.replace(table, amplitude=amp)
    first = lab.label_multiples(table, 0.005, 3.0)
    got = lab.label_converted(table, first, 3200.0)
    assert list(got) == [lab.CONVERTED] + [lab.UNEXPLAINED] * 5


def test_a_line_stronger_than_a_free_edge_is_not_a_wall(rect_map) -> None:
    """A free edge returns SH0 totally (the reference is one): echoes that line up as a
    wall but are twice the reference (range-compensated) are a coherent sum of paths,
    labelled multiple, and nothing is painted; at the reference's level the same echoes
    make a wall."""
    ds, _ = rect_map
    x = ds.pose[:, 0]
    rows = [(k, 1, 0.35) for k in range(x.size)]
    z_ref = float(ds.attrs["reference_distance"])
    for level, want_walls in ((2.0, 0), (1.0, 1)):
        table = dataclasses.replace(
            _table(rows, x), amplitude=np.full(len(rows), level * np.sqrt(z_ref / 0.35))
        )
        m = ogm.build_map(ds, MappingParams.from_dataset(ds), echoes=_remap_arrangement(table, ds))
        assert len(m.walls) == want_walls
        want = lab.MULTIPLE if want_walls == 0 else lab.WALL
        assert np.all(m.echoes.label == want)


def test_forward_model_removes_a_wall_the_beams_pass_through(rect_map) -> None:
    """The forward model: an opaque wall drawn at y = 0.8 m, between the path (y = 0.3)
    and the top edge (y = 1.0), predicts first echoes at 0.5 m that the +y beams measure
    at 0.7 m (the top edge, closed form): it is removed and its echoes relabelled; the
    true walls stay."""
    from ogm.wall_model import Wall, forward_refine

    ds, m = rect_map
    p = MappingParams.from_dataset(ds).resolved(ds)
    beams = ogm.mapping.cones_of(ds, m.echoes, p)

    def wall(phi: float, rho: float, s0: float, s1: float, rows: list[int]) -> Wall:
        return Wall(phi=phi, rho=rho, s0=s0, s1=s1, open0=False, open1=False, reach0=0.0,
                    reach1=0.0, support=np.asarray(rows, dtype=np.intp), amplitude=1.0,
                    residual=0.0)  # fmt: skip

    # normal +y: tangent t = (-1, 0), s = -x; top edge y = 1.0 and the ghost y = 0.8
    top = wall(math.pi / 2, 1.0, -1.2, 0.0, [0])
    ghost = wall(math.pi / 2, 0.8, -0.9, -0.2, [1, 2])
    labels = np.zeros(len(m.echoes), dtype=np.int8)
    kept = forward_refine([top, ghost], [top, ghost], beams, labels, p)
    assert kept == [top]
    assert labels[1] == lab.UNEXPLAINED and labels[2] == lab.UNEXPLAINED and labels[0] == 0
    assert forward_refine([top], [top], beams, labels, p) == [top]


def test_echoes_beyond_z_max_make_no_wall(rect_map) -> None:
    """z_max = 0.5 m: the top edge (0.7 m ahead) and the left/right edges beyond 0.5 m
    are not trusted; every wall foot lies within z_max of a generator."""
    ds, _ = rect_map
    m = ogm.build_map(ds, MappingParams.from_dataset(ds, z_max=0.5))
    far = m.echoes.range >= 0.5
    assert far.any() and not np.any(m.echoes.label[far] == lab.WALL)
    for _, y0, _, y1 in m.walls.segments:
        assert abs(y0 - 1.0) > 0.01 and abs(y1 - 1.0) > 0.01  # not the top edge


def test_coarse_grid_paints_the_walls(rect_map) -> None:
    """At 5 mm cells (wider than the 3 mm band) every cell a wall crosses is painted."""
    ds, fine = rect_map
    m = ogm.build_map(ds, MappingParams.from_dataset(ds, resolution=0.005))
    occ, _ = occupancy_masks(m.log_odds)
    length = sum(math.hypot(x1 - x0, y1 - y0) for x0, y0, x1, y1 in m.walls.segments)
    assert occ.sum() >= 0.9 * length / 0.005
    assert np.allclose(m.walls.segments, fine.walls.segments, atol=0.003)


def test_far_from_the_origin_gives_the_same_walls(rect_map, tmp_path) -> None:
    """The same plate and path 2 km away (site coordinates): the walls are the same,
    shifted (the accumulator works about the generators' centre, so its size does not
    grow with the distance from the origin)."""
    _, m = rect_map
    shift = 2000.0
    xs = np.arange(0.2, 0.9001, 0.02) + shift
    poses = np.column_stack([xs, np.full(xs.size, 0.3), np.zeros(xs.size)])
    x0, y0, x1, y1 = RECT
    path = synth.write_dataset(
        tmp_path / "far.h5", poses, rect=(x0 + shift, y0, x1 + shift, y1),
        arrangements=(0.0, math.pi / 2), duration=1.6e-3,
    )  # fmt: skip
    ds = ogm.read_dataset(path)
    far = ogm.build_map(ds, MappingParams.from_dataset(ds))
    got = far.walls.segments - np.array([shift, 0.0, shift, 0.0])
    assert got.shape == m.walls.segments.shape
    # head-on walls: a corner exactly at the reach (ogm.wall_model.CORNER_TIE)
    assert np.allclose(got, m.walls.segments, atol=1e-3)


def test_a_prior_other_than_one_half_leaves_unseen_cells_at_it(rect_map) -> None:
    """p_prior = 0.6 (l0 = 0.405): cells no cone reaches stay at l0 (no echo's arc takes
    l0 off them), and free cells away from the clamp are those of p_prior 0.5 plus l0."""
    ds, half = rect_map
    m = ogm.build_map(ds, MappingParams.from_dataset(ds, p_prior=0.6))
    l0 = math.log(0.6 / 0.4)
    untouched = half.log_odds == 0.0
    assert untouched.sum() > 100
    assert np.allclose(m.log_odds[untouched], l0, atol=1e-6)
    free = (half.log_odds < -0.5) & (half.log_odds > -1.5)  # free, not at the clamp
    assert free.sum() > 1000
    assert np.allclose(m.log_odds[free], half.log_odds[free] + l0, atol=1e-5)
