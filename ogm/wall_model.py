"""The specular-wall inverse sensor model (``model = "wall"``, docs/mapping.md, section 2b).

An SH0 echo from a straight edge comes from the foot of the perpendicular dropped from
the transducer: the edge is *tangent* to the echo's range circle, with its normal inside
the beam (within ``beta`` of the beam direction). So each echo (generator ``p``, beam
direction ``theta``, range ``z``) constrains the lines ``n(phi) . x = rho`` with

    rho(phi) = n(phi) . p + z,   |phi - theta| <= beta,   n(phi) = (cos phi, sin phi),

and the echoes of one wall, heard from many poses, agree on one ``(phi, rho)``. Walls
are found where they agree, by a Hough transform over these tangent constraints, the
sonar line extraction of J. D. Tardos, J. Neira, P. M. Newman and J. J. Leonard,
"Robust mapping and localization in indoor environments using sonar data", IJRR 21(4),
2002 (an echo votes for every line tangent to its arc). Walls are taken one at a time,
strongest first (:func:`extract_walls`):

1. vote every first-order candidate (:func:`ogm.echo_labels.label_multiples`,
   :func:`~ogm.echo_labels.label_converted`) into
   ``(phi, rho)`` cells of ``wall_angle_step`` x ``wall_range_step``, each cell
   summed with its two rho neighbours;
2. at the best cell, refine ``phi`` (+-1 deg, 41 steps) and ``rho`` (the mean
   residual) over the echoes within ``wall_tolerance``; keep the most inliers, then the
   least RMS; then refit the line to those inliers alone (least squares over
   ``phi +- beta``, :func:`_refit`);
3. drop the inliers whose path to the wall crosses an opaque wall already found
   (:data:`~ogm.echo_labels.OCCLUDED`: an SH wave does not pass a free edge);
4. if one point explains the inliers clearly better than the line (range circles
   through one point, least squares, RMS under ``POINT_GAIN`` times the line's, and
   the line's above ``LINE_GOOD wall_tolerance``; a wall met head-on and a point on
   the path's line give the same ranges, and ties go to the wall), or at least as
   well with the point within ``2 wall_tolerance`` of a wall already found (a corner
   of two walls returns the echo from its vertex; a weld meeting an edge, an edge's
   end), they are a point reflector (a corner, a vertex):
   :data:`~ogm.echo_labels.POINT`, not a wall;
5. the wall's *specular span* is that of the feet of its inliers, cut where the
   range-compensated amplitude ``A sqrt(z / z_ref)`` falls below half its median (the
   Kirchhoff amplitude at the end of a reflecting face is one half, -6 dB); an end that
   is not cut is *open*: the wall goes on beyond what was seen;
6. a line stronger than a free edge (compensated amplitude over
   ``MAX_EDGE_AMPLITUDE``) is a multiple; a line weaker than one (under
   ``EDGE_AMPLITUDE``) near a corner of two edges found so far and oblique to both is
   that corner's converted echo (:func:`_at_corner`);
7. forward check: of the beams that should hear the wall (its foot inside the specular
   span, normal within ``beta``, path not blocked by an opaque wall, its predicted echo
   ``A sqrt(z_ref / z)`` at least twice the detection threshold, and fewer than
   ``echoes_per_direction`` echoes nearer), at least ``wall_min_ratio`` must have an
   inlier, else the line is a coincidence of unrelated echoes (:data:`UNEXPLAINED`);
8. the wall is opaque if its compensated amplitude is at least
   ``wall_opaque_amplitude`` (a free edge reflects all: ~1; a weld a few per cent);
   echoes of the same beams within ``2 wall_tolerance`` are spent with it (one wall,
   one line).

With every wall known, a wall most of whose echoes lie behind another opaque wall is
dropped (:func:`_drop_hidden`). Then, with ``wall_forward_check``, the forward model:
each beam's first echo predicted from the opaque walls as drawn is compared with the
measured one, and a wall that more beams pass through than agree with is removed
(:func:`forward_refine`). Open ends are then carried to the nearest wall they
meet within ``wall_corner_reach`` (a corner), else extended by the beam's footprint on
the wall, at most ``wall_extension`` (:func:`close_corners`). The grid
(:func:`ogm.mapping.build_map`, :func:`paint_walls`) gets the
walls as occupied bands ``wall_band`` wide, and the free sweeps of the cones of
Algorithm 2 (the same kernel, without their occupied bands), shadowed by the walls:
so only echoes that survived classification shield anything.

Everything here reads the echoes and believed poses only. Deterministic: no random
numbers, ties go to the first cell.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from . import echo_labels as lab
from .echoes import EchoTable
from .mapping import Cones
from .params import MappingParams

__all__ = ["Wall", "WallSet", "extract_walls", "close_corners", "paint_walls"]

#: Half-range (rad) and steps of the refinement of a wall's normal angle.
REFINE_HALF = math.radians(1.0)
REFINE_STEPS = 41
#: m, a path to a wall "crosses" another wall only more than this before its foot.
CROSS_GUARD = 0.006
#: Smallest angle (rad) between two walls that meet at a corner.
CORNER_MIN_ANGLE = math.radians(20.0)
#: m, how far inside its span an open end may meet its corner (the feet nearest an end
#: may be the corner's diffraction, within ``wall_tolerance`` of the line).
CORNER_SLACK = 0.05
#: m, how far beyond a reach a corner still counts as within it. A fitted line carries
#: micrometres of its echo ranges' rounding (the baseband extraction's ranges are within
#: 0.005 mm of the full-rate ones), so a corner exactly at the reach, as on a plate
#: built for a test, fell on either side of it with the plate's distance from the origin.
CORNER_TIE = 1e-5
#: m, nearest distance at which a beam is expected to hear a wall.
NEAREST_WALL = 0.02
#: A point reflector must fit the echoes with at most this fraction of the line's RMS:
#: the ranges of a wall met head-on and of a point on the path's line are the same
#: (``|x - q|``), and ties go to the wall (plates are bounded by edges).
POINT_GAIN = 0.5
#: A line whose echoes fit it within this fraction of ``wall_tolerance`` (RMS; 1 mm at
#: 4 mm, below the paper's 1.7 mm range accuracy) is a wall whatever a point does.
LINE_GOOD = 0.25
#: Range-compensated amplitude (re the reference edge) above which a line is not one
#: reflector: a free edge returns SH0 totally (the reference is one), so a stronger
#: "wall" is a coherent sum of paths (a multiple).
MAX_EDGE_AMPLITUDE = 1.5
#: Amplitude of a free edge, at least (-3 dB re the reference: 0.9-1.1 on the built-ins).
EDGE_AMPLITUDE = 0.7
#: m, a weaker oblique line whose feet lie this close to a corner of two free edges is
#: the corner's SH0 -> S0 -> SH0 converted echo (docs/physics.md 4a), not a wall.
CORNER_ZONE = 0.15
#: Smallest angle between two edges that make a corner, and between such a line and
#: each of them.
CORNER_EDGE_ANGLE = math.radians(60.0)
#: Most walls taken from one dataset.
MAX_WALLS = 80
#: A wall's occupied log-odds is ``l_occ`` per echo, at most this many.
MAX_HITS = 4


@dataclass(frozen=True)
class Wall:
    """One wall: the line ``n . x = rho``, ``n = (cos phi, sin phi)`` pointing from the
    robot to the wall, tangent coordinate ``s = t . x`` with ``t = (-sin phi, cos phi)``.

    Attributes
    ----------
    phi, rho : float
        rad, m.
    s0, s1 : float
        m, specular span (tangent coordinates of the first and last strong foot).
    open0, open1 : bool
        Whether the wall may go on beyond ``s0`` / ``s1``.
    reach0, reach1 : float
        m, the ends' footprint extension (beyond ``s0``, ``s1``; 0 when closed).
    support : ndarray of int
        Rows (of the echo table) of its echoes.
    amplitude : float
        Median range-compensated amplitude of its echoes, re the reference.
    residual : float
        m, RMS tangent residual of its echoes.
    """

    phi: float
    rho: float
    s0: float
    s1: float
    open0: bool
    open1: bool
    reach0: float
    reach1: float
    support: NDArray[np.intp]
    amplitude: float
    residual: float

    @property
    def normal(self) -> NDArray[np.float64]:
        return np.array([math.cos(self.phi), math.sin(self.phi)])

    @property
    def tangent(self) -> NDArray[np.float64]:
        return np.array([-math.sin(self.phi), math.cos(self.phi)])

    def point(self, s: float) -> NDArray[np.float64]:
        """World point (m) at tangent coordinate ``s`` on the line."""
        return self.rho * self.normal + s * self.tangent


@dataclass(frozen=True)
class WallSet:
    """The result of :func:`extract_walls`: walls (strongest first), segments after
    :func:`close_corners` ((n, 4) m: x0, y0, x1, y1), point reflectors ((m, 2) m) with
    their echo counts, and the label of every echo (int8, :mod:`ogm.echo_labels`)."""

    walls: list[Wall]
    segments: NDArray[np.float64]
    points: NDArray[np.float64]
    point_support: NDArray[np.int64]
    labels: NDArray[np.int8]


def _angle_diff(
    a: NDArray[np.float64] | float, b: NDArray[np.float64] | float
) -> NDArray[np.float64]:
    """|a - b| wrapped to [0, pi], rad."""
    return np.abs(np.remainder(np.asarray(a) - np.asarray(b) + math.pi, 2 * math.pi) - math.pi)


def _crosses(
    px: NDArray[np.float64],
    py: NDArray[np.float64],
    fx: NDArray[np.float64],
    fy: NDArray[np.float64],
    a: NDArray[np.float64],
    b: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """Whether each path ``p -> f`` (stopped ``CROSS_GUARD`` short of ``f``) properly
    crosses the segment ``a - b``."""
    length = np.hypot(fx - px, fy - py)
    k = np.maximum(length - CROSS_GUARD, 0.0) / np.maximum(length, 1e-12)
    qx, qy = px + (fx - px) * k, py + (fy - py) * k

    def orient(
        ax: NDArray[np.float64] | float, ay: NDArray[np.float64] | float,
        bx: NDArray[np.float64] | float, by: NDArray[np.float64] | float,
        cx: NDArray[np.float64] | float, cy: NDArray[np.float64] | float,
    ) -> NDArray[np.float64]:  # fmt: skip
        return np.asarray((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))

    o1 = orient(px, py, qx, qy, a[0], a[1])
    o2 = orient(px, py, qx, qy, b[0], b[1])
    o3 = orient(a[0], a[1], b[0], b[1], px, py)
    o4 = orient(a[0], a[1], b[0], b[1], qx, qy)
    return np.asarray((o1 * o2 < 0) & (o3 * o4 < 0))


def _at_corner(centre: NDArray[np.float64], phi: float, edges: list[Wall]) -> bool:
    """Whether ``centre`` (m) lies within ``CORNER_ZONE`` of the crossing of two free
    edges found so far that meet at ``CORNER_EDGE_ANGLE`` or more, with the line of
    normal angle ``phi`` (rad) oblique to both (``CORNER_MIN_ANGLE`` or more)."""
    for i, a in enumerate(edges):
        for b in edges[i + 1 :]:
            between = float(_angle_diff(a.phi, b.phi))
            if not CORNER_EDGE_ANGLE <= between <= math.pi - CORNER_EDGE_ANGLE:
                continue
            oblique = all(
                CORNER_MIN_ANGLE <= float(_angle_diff(phi, w.phi)) <= math.pi - CORNER_MIN_ANGLE
                for w in (a, b)
            )
            if not oblique:
                continue
            m = np.array([[a.normal[0], a.normal[1]], [b.normal[0], b.normal[1]]])
            corner = np.linalg.solve(m, np.array([a.rho, b.rho]))
            if float(np.hypot(*(centre - corner))) <= CORNER_ZONE:
                return True
    return False


def _near_segments(q: NDArray[np.float64], segments: list[NDArray[np.float64]], d: float) -> bool:
    """Whether point ``q`` (m) lies within ``d`` (m) of any segment ``(x0, y0, x1, y1)``."""
    for seg in segments:
        a, b = seg[:2], seg[2:]
        ab = b - a
        u = float(np.clip((q - a) @ ab / max(float(ab @ ab), 1e-24), 0.0, 1.0))
        if float(np.hypot(*(q - a - u * ab))) <= d:
            return True
    return False


def _fit_point(
    px: NDArray[np.float64],
    py: NDArray[np.float64],
    z: NDArray[np.float64],
    th: NDArray[np.float64],
) -> tuple[NDArray[np.float64], float]:
    """The point ``q`` (m) whose distances best match the ranges (least squares, from
    the mean on-axis point), and the RMS misfit (m).

    Levenberg-Marquardt on the residuals ``|p_i - q| - z_i`` (two unknowns; NumPy only,
    so that mapping imports no SciPy), iterated until the step is below 1e-12 m: the
    minimum ``scipy.optimize.least_squares`` finds from the same start, to its tolerance
    (1e-8 relative; the tests compare the two)."""
    q = np.array([np.mean(px + z * np.cos(th)), np.mean(py + z * np.sin(th))])

    def resid(v: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        dx, dy = v[0] - px, v[1] - py
        dist = np.hypot(dx, dy)
        safe = np.maximum(dist, 1e-300)
        return dist - z, np.stack([dx / safe, dy / safe], axis=1)

    r, jac = resid(q)
    cost = float(r @ r)
    lam = 1e-3
    for _ in range(200):
        jtj, jtr = jac.T @ jac, jac.T @ r
        scale = float(np.trace(jtj)) / 2.0 or 1.0
        try:
            step = np.linalg.solve(jtj + lam * scale * np.eye(2), -jtr)
        except np.linalg.LinAlgError:
            break
        trial = q + step
        r_t, jac_t = resid(trial)
        cost_t = float(r_t @ r_t)
        if cost_t <= cost:
            q, r, jac, cost = trial, r_t, jac_t, cost_t
            lam = max(lam / 10.0, 1e-12)
            if float(np.hypot(*step)) < 1e-12:
                break
        else:
            lam *= 10.0
            if lam > 1e12:
                break
    return q, float(np.sqrt(np.mean(r**2)))


class _Accumulator:
    """Tangent-line votes of a set of echoes: cell ``(phi bin, rho bin)``."""

    def __init__(
        self, px: NDArray[np.float64], py: NDArray[np.float64], th: NDArray[np.float64],
        z: NDArray[np.float64], beta: float, p: MappingParams,
    ) -> None:  # fmt: skip
        self.dphi, self.drho = p.wall_angle_step, p.wall_range_step
        self.nphi = int(round(2 * math.pi / self.dphi))
        # rho bins of the world frame: k drho - rho_max
        self.rho_max = float(np.max(np.hypot(px, py) + z, initial=0.0)) + 0.01
        half = int(math.ceil(beta / self.dphi))
        centre = np.round(np.remainder(th, 2 * math.pi) / self.dphi).astype(np.int64)
        self.phi_bin = (centre[:, None] + np.arange(-half, half + 1)[None, :]) % self.nphi
        phi = np.asarray(self.phi_bin * self.dphi, dtype=np.float64)
        self.inside = _angle_diff(phi, th[:, None]) <= beta
        rho = px[:, None] * np.cos(phi) + py[:, None] * np.sin(phi) + z[:, None]
        rho_bin = np.round((rho + self.rho_max) / self.drho).astype(np.int64)
        # each angle's row holds only the rho bins the data can reach: about the
        # generators' centre c, rho - n . c lies within +-(max |p - c| + z). The row is
        # shifted by a whole number of bins, so the cells and their order are the world
        # frame's, and the accumulator's size does not grow with the distance from the
        # world origin (site coordinates)
        cx, cy = (float(np.mean(px)), float(np.mean(py))) if px.size else (0.0, 0.0)
        reach = float(np.max(np.hypot(px - cx, py - cy) + z, initial=0.0))
        pad = int(math.ceil(reach / self.drho)) + 2
        rows = np.arange(self.nphi) * self.dphi
        self.shift = (
            np.floor((cx * np.cos(rows) + cy * np.sin(rows) + self.rho_max) / self.drho).astype(
                np.int64
            )
            - pad
        )
        self.nrho = 2 * pad + 2
        self.rho_bin = rho_bin - self.shift[self.phi_bin]
        self.alive = np.zeros(px.size, dtype=bool)
        self.acc = np.zeros(self.nphi * self.nrho, dtype=np.int64)

    def _add(self, rows: NDArray[np.bool_], sign: int) -> None:
        """Add (+1) or remove (-1) the votes of ``rows``, each into its cell and the two
        rho neighbours (a cell wraps around in rho, as ``np.roll`` would; the end bins
        are padding and hold no votes)."""
        sel = self.inside & rows[:, None]
        ph, rh = self.phi_bin[sel], self.rho_bin[sel]
        for shift in (-1, 0, 1):  # integer counts: the order of the additions is free
            flat = ph * self.nrho + (rh + shift) % self.nrho
            np.add.at(self.acc, flat, sign)  # touches only the voted cells

    def best(self, alive: NDArray[np.bool_]) -> tuple[float, float, float]:
        """(votes, phi rad, rho m) of the best cell of the live echoes' votes, each cell
        summed with its two rho neighbours (kept up to date as echoes are spent)."""
        gone, new = self.alive & ~alive, alive & ~self.alive
        if gone.any():
            self._add(gone, -1)
        if new.any():
            self._add(new, +1)
        self.alive = alive.copy()
        b = int(np.argmax(self.acc))
        ip, ir = divmod(b, self.nrho)
        return (
            float(self.acc[b]),
            ip * self.dphi,
            (ir + int(self.shift[ip])) * self.drho - self.rho_max,
        )


@dataclass
class _Echoes:
    """The first-order candidates the walls are taken from (``rows`` into the table)."""

    rows: NDArray[np.intp]
    px: NDArray[np.float64]
    py: NDArray[np.float64]
    th: NDArray[np.float64]
    z: NDArray[np.float64]
    amp: NDArray[np.float64]  # range-compensated amplitude, re the reference

    def residual(self, phi: float, rho: float) -> NDArray[np.float64]:
        return self.px * math.cos(phi) + self.py * math.sin(phi) + self.z - rho

    def in_beam(self, phi: float, beta: float) -> NDArray[np.bool_]:
        return _angle_diff(phi, self.th) <= beta


def _refine(
    e: _Echoes, alive: NDArray[np.bool_], phi0: float, rho0: float, beta: float, tol: float
) -> tuple[float, float, NDArray[np.bool_]] | None:
    """The line near ``(phi0, rho0)`` with the most live inliers (then the least RMS),
    and its inliers; None if no angle has two."""
    best: tuple[tuple[int, float], float, float, NDArray[np.bool_]] | None = None
    for phi in phi0 + np.linspace(-REFINE_HALF, REFINE_HALF, REFINE_STEPS):
        res = e.residual(phi, rho0)
        beam = alive & e.in_beam(phi, beta)
        inl = beam & (np.abs(res) <= tol)
        if inl.sum() < 2:
            continue
        rho = rho0 + float(np.median(res[inl]))
        res = e.residual(phi, rho)
        inl = beam & (np.abs(res) <= tol)
        rho += float(res[inl].mean())
        rms = float(np.sqrt(np.mean((res[inl] - res[inl].mean()) ** 2)))
        score = (int(inl.sum()), -rms)
        if best is None or score > best[0]:
            best = (score, float(phi), rho, inl)
    return None if best is None else (best[1], best[2], best[3])


def _refit(
    e: _Echoes, idx: NDArray[np.intp], phi0: float, beta: float, step: float
) -> tuple[float, float, float]:
    """Least-squares line of a fixed set of echoes: the normal angle within ``beta`` of
    ``phi0`` (steps of ``step / 4``, every echo's beam still holding it) with the least
    RMS tangent residual, and its ``rho`` (the mean). Returns (phi, rho, rms). The set
    is not re-gathered, so the refit cannot take in other echoes; it fixes the angle of a
    wall met head-on, whose tangent votes tie over a range of angles."""
    best = (math.inf, phi0, 0.0)
    n = int(math.ceil(4 * beta / step))
    for phi in phi0 + np.arange(-n, n + 1) * (step / 4):
        if not np.all(_angle_diff(phi, e.th[idx]) <= beta):
            continue
        v = e.px[idx] * math.cos(phi) + e.py[idx] * math.sin(phi) + e.z[idx]
        rho = float(v.mean())
        rms = float(np.sqrt(np.mean((v - rho) ** 2)))
        if rms < best[0] - 1e-12:
            best = (rms, float(phi), rho)
    return best[1], best[2], best[0]


def _span(
    e: _Echoes, idx: NDArray[np.intp], phi: float, rho: float, beta: float, p: MappingParams
) -> tuple[float, float, bool, bool, float, float]:
    """Specular span ``(s0, s1)`` of a wall's echoes, whether each end is open, and each
    open end's footprint extension (m): the beam's footprint on the line beyond the
    last foot, at most ``wall_extension``."""
    t = np.array([-math.sin(phi), math.cos(phi)])
    d = rho - (e.px[idx] * math.cos(phi) + e.py[idx] * math.sin(phi))
    s = e.px[idx] * t[0] + e.py[idx] * t[1]
    strong = e.amp[idx] >= 0.5 * np.median(e.amp[idx])
    order = np.argsort(s, kind="stable")
    ss, st = s[order], strong[order]
    k0 = int(np.argmax(st))
    k1 = len(st) - 1 - int(np.argmax(st[::-1]))
    open0, open1 = k0 == 0, k1 == len(st) - 1
    s0, s1 = float(ss[k0]), float(ss[k1])
    off = np.remainder(e.th[idx] - phi + math.pi, 2 * math.pi) - math.pi
    lo = np.maximum(s + d * np.tan(off - beta), s - p.wall_extension)
    hi = np.minimum(s + d * np.tan(off + beta), s + p.wall_extension)
    reach0 = max(0.0, s0 - float(lo.min())) if open0 else 0.0
    reach1 = max(0.0, float(hi.max()) - s1) if open1 else 0.0
    return s0, s1, open0, open1, reach0, reach1


def _expected(
    wall: tuple[float, float, float, float], beams: Cones, opaque: Iterable[NDArray[np.float64]],
    amplitude: float, z_ref: float, p: MappingParams,
) -> int:  # fmt: skip
    """How many beams should hear a wall ``(phi, rho, s0, s1)`` of compensated
    ``amplitude``: its foot inside the span and in the beam, nearer than ``z_max``, not
    behind an opaque wall, predicted above twice the threshold, and fewer than
    ``echoes_per_direction`` echoes nearer than it."""
    phi, rho, s0, s1 = wall
    assert p.beta is not None
    c, s = math.cos(phi), math.sin(phi)
    dist = rho - (beams.x * c + beams.y * s)
    foot_s = -beams.x * s + beams.y * c
    sees = (dist > NEAREST_WALL) & (dist < p.z_max) & (_angle_diff(phi, beams.theta) <= p.beta)
    sees &= (foot_s >= s0) & (foot_s <= s1)
    sees &= amplitude * np.sqrt(z_ref / np.maximum(dist, 1e-3)) >= 2.0 * p.threshold
    sees &= (beams.ranges < (dist - 0.01)[:, None]).sum(axis=1) < p.echoes_per_direction
    fx, fy = beams.x + dist * c, beams.y + dist * s
    for seg in opaque:
        sees &= ~_crosses(beams.x, beams.y, fx, fy, seg[:2], seg[2:])
    return int(sees.sum())


def _check_finite(echoes: EchoTable) -> None:
    """Refuse an echo table with a non-finite or non-positive range, or a non-finite
    amplitude or position (one line naming the column)."""
    from .errors import MappingInputError

    for name in ("range", "amplitude", "x", "y", "theta"):
        col = getattr(echoes, name)
        if not np.all(np.isfinite(col)):
            raise MappingInputError(f"echo table column {name!r} holds NaN or Inf")
    if np.any(echoes.range <= 0):
        raise MappingInputError("echo table column 'range' must be positive (m)")


def compensated_amplitude(
    amplitude: NDArray[np.float64], z: NDArray[np.float64], z_ref: float
) -> NDArray[np.float64]:
    """Echo amplitudes compensated for cylindrical spreading, ``A sqrt(z / z_ref)``
    (``z`` the ranges, m; ``z_ref`` m the reference echo's distance): a free edge's echo
    is about 1 at any range, a weld's a few per cent."""
    return amplitude * np.sqrt(z / z_ref)


def _candidates(echoes: EchoTable, labels: NDArray[np.int8], z_ref: float, z_max: float) -> _Echoes:
    """The first-order candidates (labels :data:`~ogm.echo_labels.UNEXPLAINED`) nearer
    than ``z_max`` (m), with range-compensated amplitudes (``z_ref`` m)."""
    rows = np.flatnonzero((labels == lab.UNEXPLAINED) & (echoes.range < z_max))
    z = echoes.range[rows]
    return _Echoes(
        rows=rows, px=echoes.x[rows], py=echoes.y[rows], th=echoes.theta[rows], z=z,
        amp=compensated_amplitude(echoes.amplitude[rows], z, z_ref),
    )  # fmt: skip


def extract_walls(
    echoes: EchoTable, beams: Cones, p: MappingParams, *, z_ref: float, edge_units: bool = True
) -> WallSet:
    """Walls and point reflectors of a dataset's echoes, and every echo's label (the
    steps of the module docstring). ``p`` resolved (``beta`` known); ``z_ref`` m, the
    reference echo's distance (the amplitude unit, docs/design.md). ``edge_units``:
    whether the amplitudes are re a free edge's echo (the dataset's reference or a
    calibration value); if not (normalised to each A-scan's direct signal), the
    amplitude rules (opaque, stronger than an edge, a corner's converted echo, the
    forward check's detection range) are skipped: every wall is opaque."""
    assert p.beta is not None
    beta, tol = p.beta, p.wall_tolerance
    labels = lab.label_multiples(echoes, p.multiple_tolerance, p.z_max)
    assert p.group_velocity is not None
    labels = lab.label_converted(echoes, labels, p.group_velocity)
    _check_finite(echoes)
    e = _candidates(echoes, labels, z_ref, p.z_max)
    alive = np.ones(e.rows.size, dtype=bool)
    acc = _Accumulator(e.px, e.py, e.th, e.z, beta, p) if e.rows.size else None
    walls: list[Wall] = []
    found_segments: list[NDArray[np.float64]] = []  # per wall, its span as drawn so far
    edges: list[Wall] = []
    opaque_of: dict[int, NDArray[np.float64]] = {}  # wall index -> its opaque segment
    points: list[NDArray[np.float64]] = []
    point_support: list[int] = []

    def spend(sel: NDArray[np.intp], label: int) -> None:
        alive[sel] = False
        labels[e.rows[sel]] = label

    while acc is not None and len(walls) < MAX_WALLS and alive.sum() >= p.wall_min_support:
        votes, phi0, rho0 = acc.best(alive)
        if votes < p.wall_min_support:
            break
        found = _refine(e, alive, phi0, rho0, beta, tol)
        if found is None or found[2].sum() < p.wall_min_support:
            break
        phi, rho, inl = found
        idx = np.flatnonzero(inl)
        d = rho - (e.px[idx] * math.cos(phi) + e.py[idx] * math.sin(phi))
        fx, fy = e.px[idx] + d * math.cos(phi), e.py[idx] + d * math.sin(phi)
        hidden = np.zeros(idx.size, dtype=bool)
        for seg in opaque_of.values():
            hidden |= _crosses(e.px[idx], e.py[idx], fx, fy, seg[:2], seg[2:])
        spend(idx[hidden], lab.OCCLUDED)
        idx = idx[~hidden]
        if idx.size < p.wall_min_support:
            continue
        phi, rho, rms_line = _refit(e, idx, phi, beta, p.wall_angle_step)
        q, rms_point = _fit_point(e.px[idx], e.py[idx], e.z[idx], e.th[idx])
        clear_point = rms_line > LINE_GOOD * tol and rms_point < POINT_GAIN * rms_line
        on_a_wall = rms_point <= rms_line and _near_segments(q, found_segments, 2 * tol)
        if clear_point or on_a_wall:
            spend(idx, lab.POINT)
            points.append(q)
            point_support.append(int(idx.size))
            continue
        s0, s1, open0, open1, reach0, reach1 = _span(e, idx, phi, rho, beta, p)
        amplitude = float(np.median(e.amp[idx]))
        if edge_units and amplitude > MAX_EDGE_AMPLITUDE:
            spend(idx, lab.MULTIPLE)
            continue
        centre = np.array([np.mean(fx[~hidden]), np.mean(fy[~hidden])])
        if edge_units and amplitude < EDGE_AMPLITUDE and _at_corner(centre, phi, edges):
            spend(idx, lab.CONVERTED)
            continue
        heard = amplitude if edge_units else math.inf
        n_exp = _expected((phi, rho, s0, s1), beams, opaque_of.values(), heard, z_ref, p)
        if idx.size < p.wall_min_ratio * max(n_exp, 1):
            spend(idx, lab.UNEXPLAINED)
            continue
        wall = Wall(
            phi=phi, rho=rho, s0=s0, s1=s1, open0=open0, open1=open1, reach0=reach0,
            reach1=reach1, support=e.rows[idx], amplitude=amplitude, residual=rms_line,
        )  # fmt: skip
        walls.append(wall)
        spend(idx, lab.WALL)
        found_segments.append(np.concatenate([wall.point(s0 - reach0), wall.point(s1 + reach1)]))
        if not edge_units or amplitude >= p.wall_opaque_amplitude:
            opaque_of[len(walls) - 1] = found_segments[-1]
        if not edge_units or amplitude >= EDGE_AMPLITUDE:
            edges.append(wall)
        near = alive & e.in_beam(phi, beta) & (np.abs(e.residual(phi, rho)) <= 2 * tol)
        alive[near] = False  # the same wall again: spent, keeps its candidate label
    kept = _drop_hidden(walls, echoes, labels, opaque_of)
    if p.wall_forward_check:
        kept = forward_refine(kept, [walls[i] for i in opaque_of], beams, labels, p)
    segments = close_corners(kept, p.wall_corner_reach)
    return WallSet(
        walls=kept,
        segments=segments,
        points=np.asarray(points, dtype=np.float64).reshape(-1, 2),
        point_support=np.asarray(point_support, dtype=np.int64),
        labels=labels,
    )


def _drop_hidden(
    walls: list[Wall], echoes: EchoTable, labels: NDArray[np.int8],
    opaque_of: dict[int, NDArray[np.float64]],
) -> list[Wall]:  # fmt: skip
    """The walls less those most of whose echoes lie behind another opaque wall (found
    before or after it): strongest first, a wall that goes no longer hides others. Its
    echoes are relabelled :data:`~ogm.echo_labels.OCCLUDED` (``labels`` in place).

    Walls are taken strongest first, so a ghost with more echoes than the edge in
    front of it (a reverberation heard along a whole leg, the edge met head-on) is
    found before that edge and passes the occlusion test of step 3; this is the same
    test with every wall known."""
    kept: list[Wall] = []
    gone: set[int] = set()
    for i, w in enumerate(walls):
        rows = w.support
        px, py = echoes.x[rows], echoes.y[rows]
        d = w.rho - (px * w.normal[0] + py * w.normal[1])
        fx, fy = px + d * w.normal[0], py + d * w.normal[1]
        hidden = np.zeros(rows.size, dtype=bool)
        for j, seg in opaque_of.items():
            if j != i and j not in gone:
                hidden |= _crosses(px, py, fx, fy, seg[:2], seg[2:])
        if hidden.mean() > 0.5:
            gone.add(i)
            labels[rows] = lab.OCCLUDED
        else:
            kept.append(w)
    return kept


def _first_opaque(
    segments: NDArray[np.float64], beams: Cones, beta: float, z_max: float
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """Per beam, the range (m) of the first echo the segments predict (the nearest
    segment whose normal, from the apex, is within ``beta`` of the beam and whose foot
    lies on it, between ``NEAREST_WALL`` and ``z_max``) and that segment's index (-1:
    none; range ``inf``)."""
    best = np.full(beams.x.size, np.inf)
    who = np.full(beams.x.size, -1, dtype=np.intp)
    for k, (x0, y0, x1, y1) in enumerate(segments):
        t = np.array([x1 - x0, y1 - y0])
        length = float(np.hypot(*t))
        if length <= 0:
            continue
        t /= length
        nrm = np.array([t[1], -t[0]])
        side = (beams.x - x0) * nrm[0] + (beams.y - y0) * nrm[1]
        dist = np.abs(side)
        towards = np.where(side < 0, 1.0, -1.0)
        phi = np.arctan2(towards * nrm[1], towards * nrm[0])
        foot = (beams.x - x0) * t[0] + (beams.y - y0) * t[1]
        ok = (_angle_diff(phi, beams.theta) <= beta) & (foot >= 0) & (foot <= length)
        ok &= (dist > NEAREST_WALL) & (dist < z_max) & (dist < best)
        best[ok], who[ok] = dist[ok], k
    return best, who


def forward_refine(
    walls: list[Wall], opaque: list[Wall], beams: Cones, labels: NDArray[np.int8],
    p: MappingParams,
) -> list[Wall]:  # fmt: skip
    """The forward model, given the walls (the paper's future work, section 5; Thrun,
    Autonomous Robots 15, 2003): predict each beam's first echo from the opaque walls as
    drawn (corners closed, :func:`close_corners`) and compare with the measured first
    echo. An opaque wall that is the predicted first reflector of more beams whose
    measured first echo lies beyond it (the wave went through: an SH wave does not pass
    a free edge) than of beams that agree with it (within ``2 wall_tolerance``) is
    removed, greedily, up to three rounds; its echoes become
    :data:`~ogm.echo_labels.UNEXPLAINED` (``labels`` in place). A beam without an echo
    says nothing (an oblique wall reflects away from it)."""
    assert p.beta is not None
    keep = list(walls)
    for _ in range(3):
        drawn = [w for w in keep if any(w is o for o in opaque)]
        if not drawn:
            break
        drawn_segments = close_corners(drawn, p.wall_corner_reach)
        pred, who = _first_opaque(drawn_segments, beams, p.beta, p.z_max)
        meas = beams.ranges[:, 0] if beams.ranges.shape[1] else np.full(pred.size, np.inf)
        slack = 2 * p.wall_tolerance
        with np.errstate(invalid="ignore"):
            agree = np.abs(meas - pred) <= slack
        through = np.isfinite(meas) & (meas > pred + slack)
        n_through = np.bincount(who[through & (who >= 0)], minlength=len(drawn))
        n_agree = np.bincount(who[agree & (who >= 0)], minlength=len(drawn))
        gone = [w for k, w in enumerate(drawn) if n_through[k] > n_agree[k]]
        if not gone:
            break
        for w in gone:
            labels[w.support] = lab.UNEXPLAINED
        keep = [w for w in keep if not any(w is g for g in gone)]
    return keep


def _corner(w: Wall, v: Wall, reach: float) -> float | None:
    """Tangent coordinate on ``w`` where it meets ``v``'s line, if the walls cross at
    ``CORNER_MIN_ANGLE`` or more and the point lies within ``reach`` of ``v``'s extended
    span; else None."""
    den = float(w.tangent @ v.normal)
    if abs(den) < math.sin(CORNER_MIN_ANGLE):
        return None
    s = (v.rho - w.rho * float(w.normal @ v.normal)) / den
    sv = float(w.point(s) @ v.tangent)
    if sv < v.s0 - v.reach0 - reach - CORNER_TIE or sv > v.s1 + v.reach1 + reach + CORNER_TIE:
        return None
    return s


def close_corners(walls: list[Wall], reach: float) -> NDArray[np.float64]:
    """Segments (n, 4) m ``x0, y0, x1, y1`` of the walls: each open end carried to the
    nearest other wall it meets within ``reach`` (m) beyond its span, or up to
    ``CORNER_SLACK`` inside it but on the end's own half (a corner), else to its
    footprint extension; closed ends stay at their last strong foot."""
    out = np.empty((len(walls), 4), dtype=np.float64)
    for i, w in enumerate(walls):
        e0, e1 = w.s0 - w.reach0, w.s1 + w.reach1
        best0: float | None = None
        best1: float | None = None
        for j, v in enumerate(walls):
            s = None if i == j else _corner(w, v, reach)
            if s is None:
                continue
            mid = 0.5 * (w.s0 + w.s1)  # an end's corner lies on its own half
            if (
                w.open1
                and max(w.s1 - CORNER_SLACK, mid) < s <= w.s1 + reach + CORNER_TIE
                and (best1 is None or s < best1)
            ):
                best1 = s
            if (
                w.open0
                and w.s0 - reach - CORNER_TIE <= s < min(w.s0 + CORNER_SLACK, mid)
                and (best0 is None or s > best0)
            ):
                best0 = s
        if best0 is not None and best1 is not None and not best0 < best1:
            best0 = best1 = None  # one crossing for both ends: it is not two corners
        e0 = e0 if best0 is None else best0
        e1 = e1 if best1 is None else best1
        out[i, :2], out[i, 2:] = w.point(e0), w.point(e1)
    return out


def paint_walls(
    shape: tuple[int, int], origin: tuple[float, float], resolution: float,
    segments: NDArray[np.float64], support: NDArray[np.int64], p: MappingParams,
) -> NDArray[np.float32]:  # fmt: skip
    """Occupied log-odds (float32 grid of ``shape``): ``l_occ`` times the wall's echoes
    (at most ``MAX_HITS``) in every cell whose centre lies within ``wall_band / 2`` of
    a segment, or within half a cell diagonal on grids coarser than the band (so that
    every cell the segment crosses is painted); the larger where walls overlap."""
    occ = np.zeros(shape, dtype=np.float32)
    res = resolution
    half = max(0.5 * p.wall_band, 0.5 * math.sqrt(2.0) * res)  # every cell it crosses
    ox, oy = origin
    for (x0, y0, x1, y1), n in zip(segments, support, strict=True):
        c0 = max(0, int((min(x0, x1) - half - ox) / res))
        c1 = min(shape[1], int((max(x0, x1) + half - ox) / res) + 1)
        r0 = max(0, int((min(y0, y1) - half - oy) / res))
        r1 = min(shape[0], int((max(y0, y1) + half - oy) / res) + 1)
        if c1 <= c0 or r1 <= r0:
            continue
        cx = ox + (np.arange(c0, c1) + 0.5) * res
        cy = oy + (np.arange(r0, r1) + 0.5) * res
        gx, gy = np.meshgrid(cx, cy)
        ab = np.array([x1 - x0, y1 - y0])
        u = np.clip(((gx - x0) * ab[0] + (gy - y0) * ab[1]) / max(float(ab @ ab), 1e-24), 0, 1)
        dist = np.hypot(gx - (x0 + u * ab[0]), gy - (y0 + u * ab[1]))
        value = np.float32(p.l_occ * min(int(n), MAX_HITS))
        sub = occ[r0:r1, c0:c1]
        np.maximum(sub, np.where(dist <= half, value, np.float32(0)), out=sub)
    return occ
