"""Frontier planners: the next pose from the current map and the believed pose alone.

The planner sees the live log-odds grid of :class:`ogm.online.OnlineMapper` (at the
planning resolution), the mapper's two sure layers (the cells vouched for as plate, and
the opaque reflectors' cells), optionally the mapper's wall segments, and the believed
poses the robot has been driven to; it never sees the plate outline, the true poses or
the A-scans.

- Cells: obstacles (the opaque reflectors' cells, :attr:`ogm.online.OnlineMapper.opaque`:
  every edge or hole echo heard, which no later free sweep erases; without them the
  map's occupied cells, p >= 0.65; plus the cells the wall segments cross), known (swept
  free, log-odds <= :data:`FREE_LOG_ODDS`, or occupied but no obstacle: a weld, which a
  crawler drives over), the rest unknown. The footprint disc about each pose driven to
  is known free too, and a disc of ``start_radius`` about the first.
- Traversable: known cells at least ``clearance`` (the larger of the footprint and the
  standoff, plus a safety margin) from every obstacle and from the grid's border, at
  least ``unknown_clearance`` from every unknown cell and, with ``vouched_radius``, with
  every cell within it vouched for as plate (swept by a beam on its way to an echo from
  beyond the blind zone) or driven over. Paths are shortest 8-connected paths through
  traversable cells (Dijkstra, :func:`explore._plan_kernel.path_costs`); within
  ``clearance`` of the robot known cells are allowed too (:meth:`Planner.escape`), so
  that a reflector seen after the robot came does not trap it.
- Frontier: known cells beside (4-neighbour) an unknown cell; clusters are the
  8-connected components. A *candidate* is a reachable traversable cell at least half a
  ``step`` of path from the robot (nearer, the beams would see what they saw); with
  ``candidates_anywhere`` False, only one at most two cells beyond ``unknown_clearance``
  from an unknown cell (facing a frontier).
- Gain of a candidate: the unknown area (m^2) its beams would cross, rays over
  ``[-beta, beta]`` about every beam direction (forward and backward of each
  arrangement at the fixed heading) up to ``reach`` or the first obstacle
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

from ogm.grid import GridSpec, cell_box, occupancy_masks

from ._plan_kernel import beam_gain, path_costs

#: Log-odds at or below which the planner takes a cell as free: one cone's free update
#: (``l_free`` 0.4 about a prior of 0), where the map's rule (p <= 0.25) needs three.
FREE_LOG_ODDS = -0.2

__all__ = ["PLANNERS", "PlanParams", "Plan", "Paths", "Frontier", "Planner", "open_end_views"]

#: m, two wall ends nearer than this are joined (a corner the wall model closed).
WALL_END_JOIN = 0.03
#: Steps beyond an open wall end to a view of it (the views of :meth:`Planner.wall_end_plan`).
WALL_END_STEPS = 4
#: m, a view's distance from the wall's line beyond ``clearance``.
WALL_END_OFFSET = 0.03
#: Steps within which a pose driven to has seen a view.
WALL_END_SEEN = 1.2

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
    unknown_clearance : float or None
        m, how far the centre keeps from unknown cells (None: ``clearance``).
    footprint : float or None
        m, radius of the disc about each pose driven to that is known free (the robot
        stood there without touching an edge); None: ``keep_from_unknown`` + 1 cell.
    vouched_radius : float or None
        m, with a ``vouched`` layer given to :meth:`Planner.layers`: every cell this
        near a traversable cell is vouched for as plate or lies in a driven footprint.
    start_radius : float or None
        m, radius of the known-free disc about the first pose (the operator placed the
        robot at least this far from every edge); None: ``footprint``.
    candidates_anywhere : bool
        Every reachable traversable cell is a candidate (True) or only those facing a
        frontier (False).
    taut : bool
        Move along the path pulled taut through the cells it may use (True) or along
        the 8-connected grid path (False).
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
    footprint: float | None = None
    vouched_radius: float | None = None
    start_radius: float | None = None
    candidates_anywhere: bool = False
    taut: bool = False

    @property
    def keep_from_unknown(self) -> float:
        """m, how far the centre keeps from unknown cells (default half ``clearance``)."""
        return self.clearance if self.unknown_clearance is None else self.unknown_clearance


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


def _distance(cells: NDArray[np.bool_], res: float) -> NDArray[np.float64]:
    """m, each cell's distance to the nearest True cell of ``cells`` (inf if none)."""
    if not cells.any():
        return np.full(cells.shape, np.inf)
    return np.asarray(ndimage.distance_transform_edt(~cells), dtype=np.float64) * res


@dataclass(frozen=True)
class Paths:
    """Shortest paths from the robot's cell ``start`` (row, col) through ``usable``:
    each cell's length (cells) and predecessor (:func:`explore._plan_kernel.path_costs`)."""

    start: tuple[int, int]
    usable: NDArray[np.bool_]
    cost: NDArray[np.float64]
    prev: NDArray[np.int64]


def open_end_views(walls: NDArray[np.float64], step: float, offset: float) -> NDArray[np.float64]:
    """(k, 2) m, the views of the open ends of ``walls`` ((n, 4) m segments): for each end
    that no other wall's end lies within :data:`WALL_END_JOIN` of, the points
    ``j step`` beyond it along the wall (``j = 1 .. WALL_END_STEPS``) at ``offset`` from
    its line, on either side; the starts of the segments first, then their ends."""
    seg = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
    n = len(seg)
    ends = np.concatenate([seg[:, :2], seg[:, 2:]])  # (2n, 2)
    owner = np.concatenate([np.arange(n), np.arange(n)])
    views: list[NDArray[np.float64]] = []
    for e in range(2 * n):
        other = owner != owner[e]
        if other.any() and np.hypot(*(ends[other] - ends[e]).T).min() < WALL_END_JOIN:
            continue
        a, b = ends[e], ends[(e + n) % (2 * n)]  # the open end and the wall's other end
        length = float(np.hypot(*(a - b)))
        if length <= 0:
            continue
        u = (a - b) / length  # along the wall, out of its open end
        normal = np.array([-u[1], u[0]])
        for j in range(1, WALL_END_STEPS + 1):
            for side in (1.0, -1.0):
                views.append(a + u * (j * step) + side * offset * normal)
    return np.array(views).reshape(-1, 2)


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
        yy, xx = np.mgrid[0:ny, 0:nx]
        #: m, each cell centre's distance to the grid's border
        self._border = (np.minimum(np.minimum(yy, ny - 1 - yy), np.minimum(xx, nx - 1 - xx))
                        + 0.5) * self.grid.resolution  # fmt: skip
        fp = self.params.footprint
        self._disc = self._disc_offsets(
            (self.params.keep_from_unknown + self.grid.resolution) if fp is None else fp
        )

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
        disc = self._disc
        if not self.swath.any() and self.params.start_radius is not None:
            disc = self._disc_offsets(self.params.start_radius)
        rr, cc = r + disc[0], c + disc[1]
        ok = self.grid.contains(rr, cc)
        self.swath[rr[ok], cc[ok]] = True

    # ---- the map as the planner reads it ------------------------------------------------
    def layers(
        self,
        log_odds: NDArray[np.float32],
        walls: NDArray[np.float64] | None = None,
        vouched: NDArray[np.bool_] | None = None,
        obstacles: NDArray[np.bool_] | None = None,
    ) -> dict[str, NDArray[np.bool_]]:
        """occupied, known_free, unknown, traversable and frontier cells of the map;
        ``walls`` ((n, 4) m segments of the mapper's wall model) count as occupied.

        ``vouched`` (bool, the live grid): the cells vouched for as plate
        (:attr:`ogm.online.OnlineMapper.vouched`), for ``vouched_radius``.
        ``obstacles`` (bool): the reflectors the robot cannot cross
        (:attr:`ogm.online.OnlineMapper.opaque`); given, they replace the map's occupied
        cells as obstacles, and the map's other occupied cells (a weld's echoes) are
        known and passable."""
        occ, _ = occupancy_masks(log_odds)
        passable = np.zeros(occ.shape, dtype=bool)
        if obstacles is not None:
            # the reflectors the robot cannot cross are the given ones; the map's other
            # occupied cells (a weld's echoes) are known and passable
            passable, occ = occ & ~obstacles, obstacles.copy()
        if walls is not None and len(walls):
            from eval.map_scores import Grid, rasterise_segments

            g = self.grid
            occ = occ | rasterise_segments(walls, Grid(g.origin, g.resolution, g.shape))
        free = np.asarray(log_odds) <= FREE_LOG_ODDS
        known = (free | self.swath | passable) & ~occ
        unknown = ~occ & ~known
        P = self.params
        res = self.grid.resolution
        trav = np.zeros(occ.shape, dtype=bool)
        frontier = np.zeros(occ.shape, dtype=bool)
        zone = np.zeros(occ.shape, dtype=bool)
        self._d_occ = np.full(occ.shape, np.inf)
        sure_rule = vouched is not None and P.vouched_radius is not None
        # the cells that can be traversable: known ones, and with the vouched rule only
        # those vouched for or driven over (far fewer: no free sweep of a beam that heard
        # nothing, no sweep beyond the first echo)
        core = known & (vouched | self.swath) if vouched is not None and sure_rule else known
        rows = np.flatnonzero(core.any(axis=1))
        if rows.size:
            # the distances are needed only about those cells: within their box grown by
            # the largest distance compared (plus two cells), every test below is exact
            # for the cells of the box (a nearer cell of the other kind lies inside it)
            cols = np.flatnonzero(core.any(axis=0))
            reach = max(P.clearance, P.keep_from_unknown, P.vouched_radius or 0.0)
            box = cell_box(rows, cols, int(math.ceil(reach / res)) + 2, occ.shape)
            o, k, u = occ[box], known[box], unknown[box]
            d_occ = _distance(o, res)
            self._d_occ[box] = d_occ
            d_unk = _distance(u, res)
            t = k & (d_occ >= P.clearance) & (d_unk >= P.keep_from_unknown)
            t &= self._border[box] >= P.clearance
            if sure_rule:
                assert vouched is not None and P.vouched_radius is not None
                sure = vouched[box] | self.swath[box]
                t &= _distance(~sure, res) >= P.vouched_radius
            trav[box] = t
            pu = np.pad(unknown, 1, constant_values=False)
            near_unknown = pu[:-2, 1:-1] | pu[2:, 1:-1] | pu[1:-1, :-2] | pu[1:-1, 2:]
            frontier = known & near_unknown
            facing = d_unk <= P.keep_from_unknown + 2.0 * res
            zone[box] = t if P.candidates_anywhere else t & facing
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
        vouched: NDArray[np.bool_] | None = None,
        obstacles: NDArray[np.bool_] | None = None,
    ) -> Plan:
        """The next believed pose from the live map, the mapper's walls (segments, m)
        and the current believed pose."""
        P = self.params
        res = self.grid.resolution
        L = self.layers(log_odds, walls, vouched, obstacles)
        paths = self.paths(L, pose)
        if paths is None:
            return Plan(None, None, "the robot is outside the planning grid")
        cost = paths.cost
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
        return self._toward(paths, (int(rows[i]), int(cols[i])), pose, "moving", int(rows.size))

    def wall_end_plan(
        self,
        log_odds: NDArray[np.float32],
        pose: NDArray[np.float64],
        walls: NDArray[np.float64],
        visited: NDArray[np.float64],
        vouched: NDArray[np.bool_] | None = None,
        obstacles: NDArray[np.bool_] | None = None,
    ) -> Plan:
        """The next pose toward a view of a wall beyond one of its open ends, once no
        frontier is worth a move (the second phase of an exploration).

        A wall is drawn where echoes met it at normal incidence, and an edge is heard so
        only from a pose whose perpendicular foot falls on it: the open ends of the
        walls found so far (``walls``, (n, 4) m; an end is open when no other wall ends
        within :data:`WALL_END_JOIN` of it) are where an edge may go on unheard. The
        views are the points ``k`` steps beyond an open end along the wall
        (``k = 1 .. WALL_END_STEPS``) at ``clearance + WALL_END_OFFSET`` from its line,
        on either side; the goal is the nearest reachable traversable one (path length)
        farther than ``WALL_END_SEEN`` steps from every pose driven to (``visited``,
        (m, 3): from there the wall was heard about that view's foot). None when there is
        none."""
        P = self.params
        res = self.grid.resolution
        L = self.layers(log_odds, walls, vouched, obstacles)
        paths = self.paths(L, pose)
        views = open_end_views(walls, P.step, P.clearance + WALL_END_OFFSET)
        if paths is None or not len(views):
            return Plan(None, None, "no wall end to view")
        ok = np.ones(len(views), dtype=bool)
        seen = np.asarray(visited, dtype=np.float64).reshape(-1, 3)[:, :2]
        if seen.size:
            near = np.hypot(
                views[:, None, 0] - seen[None, :, 0], views[:, None, 1] - seen[None, :, 1]
            )
            ok &= near.min(axis=1) >= WALL_END_SEEN * P.step
        r, c = self.grid.world_to_index(views[:, 0], views[:, 1])
        ok &= self.grid.contains(r, c)
        r, c = np.where(ok, r, 0), np.where(ok, c, 0)
        ok &= L["traversable"][r, c] & np.isfinite(paths.cost[r, c])
        ok &= paths.cost[r, c] * res >= 0.5 * P.step
        if not ok.any():
            return Plan(None, None, "no wall end to view")
        i = int(np.argmin(np.where(ok, paths.cost[r, c], np.inf)))  # the first of the nearest
        return self._toward(paths, (int(r[i]), int(c[i])), pose, "viewing a wall end")

    def paths(self, L: dict[str, NDArray[np.bool_]], pose: NDArray[np.float64]) -> Paths | None:
        """The shortest paths from the robot's cell at ``pose`` through the cells it may
        use (:meth:`escape` of the layers ``L`` of the same map), or None when it is off
        the grid."""
        r0, c0 = self.cell_of(float(pose[0]), float(pose[1]))
        if not self.grid.contains(np.asarray(r0), np.asarray(c0)):
            return None
        usable = self.escape(L, r0, c0)
        cost, prev = path_costs(usable, r0, c0)
        return Paths((r0, c0), usable, cost, prev)

    def _toward(
        self, paths: Paths, goal: tuple[int, int], pose: NDArray[np.float64], reason: str,
        candidates: int = 0,
    ) -> Plan:  # fmt: skip
        """The plan of one step toward the cell ``goal`` along ``paths``."""
        usable = paths.usable if self.params.taut else None
        nxt = self._advance(paths.prev, paths.start, goal, pose, usable)
        gx, gy = self.grid.index_to_world(goal[0], goal[1])
        return Plan(nxt, (float(gx), float(gy)), reason, candidates)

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

    def _visible(
        self, a: NDArray[np.float64], b: NDArray[np.float64], usable: NDArray[np.bool_]
    ) -> bool:
        """Whether the segment a-b (m) stays in ``usable`` cells (sampled every half cell)."""
        n = max(2, int(math.ceil(2.0 * float(np.hypot(*(b - a))) / self.grid.resolution)) + 1)
        t = np.linspace(0.0, 1.0, n)
        r, c = self.grid.world_to_index(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
        r, c = np.asarray(r, dtype=np.intp), np.asarray(c, dtype=np.intp)
        if not self.grid.contains(r, c).all():
            return False
        return bool(usable[r, c].all())

    def _taut(self, pts: NDArray[np.float64], usable: NDArray[np.bool_]) -> NDArray[np.float64]:
        """The grid path ``pts`` (m) pulled taut: from each kept point, on to the farthest
        later point in straight sight through ``usable`` cells (string pulling)."""
        out = [pts[0]]
        i = 0
        while i < len(pts) - 1:
            j = len(pts) - 1
            while j > i + 1 and not self._visible(pts[i], pts[j], usable):
                j -= 1
            out.append(pts[j])
            i = j
        return np.array(out)

    def _advance(
        self, prev: NDArray[np.int64], start: tuple[int, int], goal: tuple[int, int],
        pose: NDArray[np.float64], usable: NDArray[np.bool_] | None = None,
    ) -> NDArray[np.float64]:  # fmt: skip
        """The pose ``step`` m along the shortest path from ``pose`` to ``goal`` (the
        goal itself when nearer), at the fixed heading; with ``usable`` (the cells the
        path may use), along the path pulled taut through them."""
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
        if usable is not None and len(pts) > 2:
            pts = self._taut(pts, usable)
        seg = np.hypot(*np.diff(pts, axis=0).T)
        along = np.concatenate([[0.0], np.cumsum(seg)])
        target = min(self.params.step, float(along[-1]))
        k = int(np.searchsorted(along, target, side="left"))
        k = max(1, min(k, len(pts) - 1))
        t = (target - along[k - 1]) / seg[k - 1] if seg[k - 1] > 0 else 1.0
        xy = pts[k - 1] + t * (pts[k] - pts[k - 1])
        return np.array([xy[0], xy[1], self.params.heading])
