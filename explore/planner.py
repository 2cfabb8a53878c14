"""Frontier planners: the next pose from the current map and the believed pose alone.

The planner sees the live log-odds grid of :class:`ogm.online.OnlineMapper` (at the
planning resolution), the mapper's wall segments (refitted every few poses) and the
believed poses the robot has been driven to; it never sees the plate outline, the true
poses or the A-scans.

- Cells: occupied (p >= 0.65, :func:`ogm.grid.occupancy_masks`, plus the cells the wall
  segments cross), free (log-odds <= :data:`FREE_LOG_ODDS`: swept free by at least one
  cone), the rest unknown. Small discs (``unknown_clearance`` + 1 cell) about the
  believed poses driven to are known free too, so that the robot can leave where it
  stands.
- Traversable: known-free cells at least ``clearance`` (footprint + safety margin) from
  every occupied cell and from the grid's border, and at least ``unknown_clearance``
  from every unknown cell. Paths are shortest 8-connected paths through traversable
  cells (Dijkstra, :func:`explore._plan_kernel.path_costs`); within ``clearance`` of
  the robot known-free cells are allowed too (:meth:`Planner.escape`), so that a
  reflector seen after the robot came does not trap it.
- Frontier: known-free cells beside (4-neighbour) an unknown cell; clusters are the
  8-connected components. A *candidate* is a traversable cell at most two cells beyond
  ``unknown_clearance`` from an unknown cell (it faces a frontier), reachable, and at
  least half a ``step`` of path from the robot (nearer, the beams would see what they
  saw).
- Gain of a candidate: the unknown area (m^2) its beams would cross, rays over
  ``[-beta, beta]`` about every beam direction (forward and backward of each
  arrangement at the fixed heading) up to ``reach`` or the first occupied cell
  (:func:`explore._plan_kernel.beam_gain`). A move is *worth it* when the gain is at
  least ``min_gain``.

Planners: ``frontier`` goes to the nearest worthwhile candidate (path length, ties to
the larger gain), re-chosen after every measurement; ``random-frontier`` (the baseline
of the frontier literature) picks one frontier cluster with a worthwhile candidate at
random (its own seeded stream) and drives to that cluster's nearest worthwhile
candidate, keeping the goal until it is reached or stops being worth it; ``gain``
maximises gain per metre, ``gain / (path + 0.1 m)``. All stop when no candidate is
worth a move; the clusters left are reported as unexplored frontier.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from ogm.grid import GridSpec, occupancy_masks

from ._plan_kernel import beam_gain, path_costs

#: Log-odds at or below which the planner takes a cell as free: one cone's free update
#: (``l_free`` 0.4 about a prior of 0), where the map's rule (p <= 0.25) needs three.
FREE_LOG_ODDS = -0.2

__all__ = ["PLANNERS", "PlanParams", "Plan", "Frontier", "Planner"]

#: The planners of ``gwogm explore --planner``.
PLANNERS = ("frontier", "random-frontier", "gain")


@dataclass(frozen=True)
class PlanParams:
    """What the planner knows of the robot and what it looks for.

    Attributes
    ----------
    clearance : float
        m, radius of the robot's footprint: the centre keeps this far from every
        occupied cell (and the crash rule of :mod:`explore.loop` uses it against the
        true plate).
    step : float
        m, distance driven between two measurements.
    heading : float
        rad, the robot's fixed heading.
    arrangements : tuple of float
        rad, arrangement angles relative to the heading.
    beta : float
        rad, half-angle of a beam (the mapper's).
    reach : float
        m, range of the gain estimate.
    min_gain : float
        m^2 of unknown area a move must promise.
    max_candidates : int
        Most candidates whose gain is computed per plan (evenly spaced in cell order).
    min_frontier : int
        Cells of the smallest frontier cluster reported.
    """

    clearance: float
    step: float
    heading: float
    arrangements: tuple[float, ...]
    beta: float
    reach: float = 1.0
    min_gain: float = 0.004
    max_candidates: int = 300
    min_frontier: int = 3
    unknown_clearance: float | None = None

    @property
    def keep_from_unknown(self) -> float:
        """m, how far the centre keeps from unknown cells (default half ``clearance``)."""
        return 0.5 * self.clearance if self.unknown_clearance is None else self.unknown_clearance


@dataclass(frozen=True)
class Frontier:
    """A frontier cluster: centroid (m), cells, whether a worthwhile candidate of it is
    reachable."""

    x: float
    y: float
    cells: int
    reachable: bool


@dataclass(frozen=True)
class Plan:
    """The outcome of one planning step: the next believed pose, or None (stop)."""

    pose: NDArray[np.float64] | None
    goal: tuple[float, float] | None
    reason: str
    candidates: int = 0


@dataclass
class Planner:
    """The planner's state: the visited swath and the random-frontier goal.

    Parameters
    ----------
    kind : one of :data:`PLANNERS`
    grid : GridSpec of the live map (the planning grid)
    params : PlanParams
    seed : int, the random-frontier choices' stream
    """

    kind: str
    grid: GridSpec
    params: PlanParams
    seed: int = 0
    swath: NDArray[np.bool_] = field(init=False)
    _d_occ: NDArray[np.float64] = field(init=False, repr=False)
    goal: tuple[int, int] | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        if self.kind not in PLANNERS:
            raise ValueError(f"planner must be one of {PLANNERS}, got {self.kind!r}")
        self.swath = np.zeros(self.grid.shape, dtype=bool)
        self.rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(7, 1)))
        ny, nx = self.grid.shape
        self._yy, self._xx = np.mgrid[0:ny, 0:nx]
        self._disc = self._disc_offsets(self.params.keep_from_unknown + self.grid.resolution)

    def _disc_offsets(self, radius: float) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        r = int(math.ceil(radius / self.grid.resolution))
        dy, dx = np.mgrid[-r : r + 1, -r : r + 1]
        keep = np.hypot(dx, dy) * self.grid.resolution <= radius
        return dy[keep], dx[keep]

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        r, c = self.grid.world_to_index(x, y)
        return int(r), int(c)

    def visit(self, pose: NDArray[np.float64]) -> None:
        """Mark the footprint disc about a believed pose as known free."""
        r, c = self.cell_of(float(pose[0]), float(pose[1]))
        rr, cc = r + self._disc[0], c + self._disc[1]
        ok = self.grid.contains(rr, cc)
        self.swath[rr[ok], cc[ok]] = True

    # ---- the map as the planner reads it ------------------------------------------------
    def layers(
        self, log_odds: NDArray[np.float32], walls: NDArray[np.float64] | None = None
    ) -> dict[str, NDArray[np.bool_]]:
        """occupied, known_free, unknown, traversable and frontier cells of the map;
        ``walls`` ((n, 4) m segments of the mapper's wall model) count as occupied."""
        occ, _ = occupancy_masks(log_odds)
        if walls is not None and len(walls):
            from eval.map_scores import Grid, rasterise_segments

            g = self.grid
            occ = occ | rasterise_segments(walls, Grid(g.origin, g.resolution, g.shape))
        free = np.asarray(log_odds) <= FREE_LOG_ODDS
        known = (free | self.swath) & ~occ
        unknown = ~occ & ~known
        res = self.grid.resolution
        d_occ = (
            ndimage.distance_transform_edt(~occ) * res if occ.any() else np.full(occ.shape, np.inf)
        )
        self._d_occ = d_occ
        ny, nx = self.grid.shape
        border = (
            np.minimum(
                np.minimum(self._yy, ny - 1 - self._yy), np.minimum(self._xx, nx - 1 - self._xx)
            )
            + 0.5
        ) * res
        d_unk = ndimage.distance_transform_edt(~unknown) * res if unknown.any() else np.inf
        trav = (
            known
            & (d_occ >= self.params.clearance)
            & (d_unk >= self.params.keep_from_unknown)
            & (border >= self.params.clearance)
        )
        pad = np.pad(unknown, 1, constant_values=False)
        near_unknown = pad[:-2, 1:-1] | pad[2:, 1:-1] | pad[1:-1, :-2] | pad[1:-1, 2:]
        frontier = known & near_unknown
        zone = trav & (d_unk <= self.params.keep_from_unknown + 2.0 * res)
        return {
            "candidate_zone": zone,
            "occupied": occ,
            "known_free": known,
            "unknown": unknown,
            "traversable": trav,
            "frontier": frontier,
        }

    def escape(self, L: dict[str, NDArray[np.bool_]], r0: int, c0: int) -> NDArray[np.bool_]:
        """The cells a path may use from the robot's cell ``(r0, c0)``: the traversable
        ones, and the known-free ones within ``clearance`` of the robot that are no
        nearer a known reflector than the robot's cell (a reflector seen after the robot
        came may leave it closer than the clearance: it can back away from it).
        :meth:`layers` of the same map must have been called first."""
        trav = L["traversable"].copy()
        n = int(math.ceil(self.params.clearance / self.grid.resolution))
        ny, nx = self.grid.shape
        a, b = max(0, r0 - n), min(ny, r0 + n + 1)
        c, d = max(0, c0 - n), min(nx, c0 + n + 1)
        yy, xx = np.mgrid[a:b, c:d]
        near = np.hypot(yy - r0, xx - c0) * self.grid.resolution <= self.params.clearance
        # never nearer a known reflector than the robot is now
        keep = self._d_occ[a:b, c:d] >= min(float(self._d_occ[r0, c0]), self.params.clearance)
        trav[a:b, c:d] |= near & L["known_free"][a:b, c:d] & keep
        trav[r0, c0] = True
        return trav

    def _beam_angles(self) -> NDArray[np.float64]:
        a = self.params.heading + np.asarray(self.params.arrangements, dtype=np.float64)
        return np.concatenate([a, a + math.pi])

    def frontiers(
        self, layers: dict[str, NDArray[np.bool_]], worth: NDArray[np.bool_] | None = None
    ) -> tuple[list[Frontier], NDArray[np.int32]]:
        """The frontier clusters of at least ``min_frontier`` cells and their label grid;
        ``worth``: cells of reachable worthwhile candidates (marks the clusters they
        serve as reachable)."""
        lab, n = ndimage.label(layers["frontier"], structure=np.ones((3, 3), dtype=int))
        out: list[Frontier] = []
        near = None
        if worth is not None and worth.any():
            grow = int(math.ceil(self.params.keep_from_unknown / self.grid.resolution)) + 3
            near = ndimage.binary_dilation(worth, iterations=grow)
        for k in range(1, n + 1):
            m = lab == k
            cells = int(m.sum())
            if cells < self.params.min_frontier:
                continue
            rows, cols = np.nonzero(m)
            x, y = self.grid.index_to_world(rows.mean(), cols.mean())
            reach = bool(near is not None and (near & m).any())
            out.append(Frontier(float(x), float(y), cells, reach))
        return out, lab.astype(np.int32)

    # ---- one planning step --------------------------------------------------------------
    def plan(
        self,
        log_odds: NDArray[np.float32],
        pose: NDArray[np.float64],
        walls: NDArray[np.float64] | None = None,
    ) -> Plan:
        """The next believed pose from the live map, the mapper's walls (segments, m)
        and the current believed pose."""
        P = self.params
        res = self.grid.resolution
        L = self.layers(log_odds, walls)
        r0, c0 = self.cell_of(float(pose[0]), float(pose[1]))
        if not self.grid.contains(np.asarray(r0), np.asarray(c0)):
            return Plan(None, None, "the robot is outside the planning grid")
        cost, prev = path_costs(self.escape(L, r0, c0), r0, c0)
        # a goal nearer than half a step is no move: the beams would see what they saw
        cand = L["candidate_zone"] & np.isfinite(cost) & (cost * res >= 0.5 * P.step)
        rows, cols = np.nonzero(cand)
        if rows.size == 0:
            self.goal = None
            return Plan(None, None, "no reachable frontier")
        if rows.size > P.max_candidates:
            pick = np.linspace(0, rows.size - 1, P.max_candidates).round().astype(np.intp)
            rows, cols = rows[pick], cols[pick]
        gain = beam_gain(
            L["unknown"], L["occupied"], rows.astype(np.int64), cols.astype(np.int64),
            self._beam_angles(), P.beta, P.reach / res, 5,
        ) * res**2  # fmt: skip
        ok = gain >= P.min_gain
        if not ok.any():
            self.goal = None
            return Plan(None, None, "no frontier worth a move", int(rows.size))
        rows, cols, gain = rows[ok], cols[ok], gain[ok]
        d = cost[rows, cols] * res
        if self.kind == "frontier":
            i = int(np.lexsort((-gain, d))[0])
        elif self.kind == "gain":
            i = int(np.argmax(gain / (d + 0.1)))
        else:
            i = self._random_goal(rows, cols, d, L)
        goal = (int(rows[i]), int(cols[i]))
        nxt = self._advance(prev, (r0, c0), goal, pose)
        gx, gy = self.grid.index_to_world(goal[0], goal[1])
        return Plan(nxt, (float(gx), float(gy)), "moving", int(rows.size))

    def _random_goal(
        self, rows: NDArray[np.intp], cols: NDArray[np.intp], d: NDArray[np.float64],
        L: dict[str, NDArray[np.bool_]],
    ) -> int:  # fmt: skip
        """Keep the current goal if it is still a worthwhile candidate and not reached;
        else a random frontier cluster among those with a worthwhile candidate, and its
        nearest one."""
        if self.goal is not None:
            hit = np.flatnonzero((rows == self.goal[0]) & (cols == self.goal[1]))
            if hit.size and d[hit[0]] > 0:
                return int(hit[0])
        _, lab = self.frontiers(L)
        grow = int(math.ceil(self.params.keep_from_unknown / self.grid.resolution)) + 3
        near = ndimage.grey_dilation(lab, size=(2 * grow + 1, 2 * grow + 1))
        cluster = near[rows, cols]
        ids = np.unique(cluster)
        pickid = int(self.rng.choice(ids))
        members = np.flatnonzero(cluster == pickid)
        i = int(members[np.argmin(d[members])])
        self.goal = (int(rows[i]), int(cols[i]))
        return i

    def _advance(
        self, prev: NDArray[np.int64], start: tuple[int, int], goal: tuple[int, int],
        pose: NDArray[np.float64],
    ) -> NDArray[np.float64]:  # fmt: skip
        """The pose ``step`` m along the shortest path from ``pose`` to ``goal`` (the
        goal itself when nearer), at the fixed heading."""
        nx = self.grid.shape[1]
        cells = []
        v = goal[0] * nx + goal[1]
        s = start[0] * nx + start[1]
        while v != s and v >= 0:
            cells.append(v)
            v = int(prev.flat[v])
        cells.reverse()
        r = np.array([c // nx for c in cells])
        c = np.array([c % nx for c in cells])
        x, y = self.grid.index_to_world(r, c)
        pts = np.column_stack([np.concatenate([[pose[0]], x]), np.concatenate([[pose[1]], y])])
        seg = np.hypot(*np.diff(pts, axis=0).T)
        along = np.concatenate([[0.0], np.cumsum(seg)])
        target = min(self.params.step, float(along[-1]))
        k = int(np.searchsorted(along, target, side="left"))
        k = max(1, min(k, len(pts) - 1))
        t = (target - along[k - 1]) / seg[k - 1] if seg[k - 1] > 0 else 1.0
        xy = pts[k - 1] + t * (pts[k] - pts[k - 1])
        return np.array([xy[0], xy[1], self.params.heading])
