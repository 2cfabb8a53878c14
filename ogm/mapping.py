"""From a dataset to an occupancy map: cones, grid extent, Algorithm 1 over all cones."""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gwcore.frames import beam_angles, sensor_to_world

from ._kernel import ConeArrays, GridFrame, InverseModel
from .dataset import Dataset, read_dataset, sha256_of
from .echoes import EchoTable, extract_echoes, normalisation
from .errors import MappingInputError
from .grid import GridSpec
from .mapfile import OccupancyMap, write_map
from .params import MappingParams
from .walls import Walls, fit_walls

if TYPE_CHECKING:
    from .wall_model import Wall, WallSet

__all__ = [
    "Cones",
    "cones_of",
    "grid_for",
    "map_extent",
    "build_map",
    "map_layers",
    "map_file",
    "apply_cones_to_grid",
    "occupied_evidence",
    "shadow_limits",
    "free_radius",
]


@dataclass(frozen=True)
class Cones:
    """One cone per (pose, arrangement, direction), in that order (+1 before -1).

    Attributes
    ----------
    x, y : (n,) float64
        m, apex (generator world position).
    theta : (n,) float64
        rad, beam world direction.
    ranges : (n, K) float64
        m, echo ranges ascending; ``inf`` where absent or >= z_max.
    """

    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    ranges: np.ndarray

    def __len__(self) -> int:
        return int(self.x.size)


def cones_of(ds: Dataset, echoes: EchoTable, params: MappingParams) -> Cones:
    """Every cone of the dataset, with the echoes of ``echoes`` placed in their cones."""
    n_p, n_a = ds.pose.shape[0], ds.arrangement.size
    k = params.echoes_per_direction
    ang = beam_angles(ds.pose, ds.arrangement)  # (P, A)
    apex = sensor_to_world(ds.pose, ds.arrangement, ds.generator_offset)  # (P, A, 2)
    x = np.repeat(apex[..., 0].reshape(-1), 2)
    y = np.repeat(apex[..., 1].reshape(-1), 2)
    th = np.stack([ang, ang + math.pi], axis=-1).reshape(-1)
    # to [-pi, pi) by this formula, not by wrap_angle: the maps depend on these bits
    th = np.remainder(th + math.pi, 2 * math.pi) - math.pi
    ranges = np.full((n_p * n_a * 2, k), np.inf)
    fill = np.zeros(n_p * n_a * 2, dtype=np.int64)
    order = np.lexsort((echoes.range, -echoes.direction, echoes.arrangement, echoes.pose))
    for i in order:
        z = float(echoes.range[i])
        if not z < params.z_max:
            continue
        cone = (int(echoes.pose[i]) * n_a + int(echoes.arrangement[i])) * 2 + (
            0 if echoes.direction[i] > 0 else 1
        )
        if fill[cone] < k:
            ranges[cone, fill[cone]] = z
            fill[cone] += 1
    return Cones(x=x, y=y, theta=th, ranges=ranges)


def _generator_positions(ds: Dataset) -> tuple[np.ndarray, np.ndarray]:
    """World (x, y) m of the generator at every believed pose and arrangement, (P*A,)."""
    apex = sensor_to_world(ds.pose, ds.arrangement, ds.generator_offset)  # (P, A, 2)
    return apex[..., 0].reshape(-1), apex[..., 1].reshape(-1)


def _echo_points(echoes: EchoTable, params: MappingParams) -> tuple[np.ndarray, np.ndarray]:
    """World (x, y) m of each echo's on-axis point, ``(x + z cos theta, y + z sin theta)``
    from its generator position ``(x, y)`` along its beam direction ``theta`` at its range
    ``z``, over the echoes with ``z < z_max`` (the ones that are mapped)."""
    keep = echoes.range < params.z_max
    z, th = echoes.range[keep], echoes.theta[keep]
    return echoes.x[keep] + z * np.cos(th), echoes.y[keep] + z * np.sin(th)


def map_extent(
    ds: Dataset,
    params: MappingParams,
    *,
    echoes: EchoTable | None = None,
    grow: float = 0.0,
) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) m of a map before its origin is snapped to the cells.

    ``params.extent`` when given; else the smallest box holding every believed generator
    position (all poses and arrangements) and every on-axis point of ``echoes``
    (:func:`_echo_points`), grown by ``grow`` m, then by ``margin``. Nothing but the
    believed poses, the sensor offsets and the echoes enters: no truth, no plate outline.
    :func:`grid_for` gives the echoes and no ``grow``; :func:`ogm.budget.map_memory`,
    before any echo exists, no echoes and ``grow = z_max``, which bounds the grid of
    :func:`grid_for` (an on-axis point lies less than ``z_max`` from its generator).
    """
    if params.extent is not None:
        x0, y0, x1, y1 = params.extent
        return x0, y0, x1, y1
    x, y = _generator_positions(ds)
    if echoes is not None:
        ex, ey = _echo_points(echoes, params)
        x, y = np.concatenate([x, ex]), np.concatenate([y, ey])
    g = grow + params.margin
    return (float(x.min()) - g, float(y.min()) - g, float(x.max()) + g, float(y.max()) + g)


def grid_for(ds: Dataset, echoes: EchoTable, params: MappingParams) -> GridSpec:
    """The grid of a map.

    ``params.extent`` when given; else :func:`map_extent` of the believed generator
    positions and the echoes' on-axis points plus ``margin``, its origin snapped down to a
    multiple of ``resolution``. The on-axis point of each echo is in the grid; the ends of
    a wide arc and free sweeps (of cones without an echo, up to ``no_echo_range``) that
    leave it are clipped.
    """
    return _grid_of(map_extent(ds, params, echoes=echoes), params)


def _grid_of(box: tuple[float, float, float, float], params: MappingParams) -> GridSpec:
    """The grid covering ``box`` (x0, y0, x1, y1) m: an automatic box (no
    ``params.extent``) has its origin snapped down to a multiple of ``resolution``, so
    maps of one plate share cell boundaries. Refuses more than 4e8 cells."""
    res = params.resolution
    x0, y0, x1, y1 = box
    if params.extent is None:
        x0, y0 = math.floor(x0 / res) * res, math.floor(y0 / res) * res
    n_cells = (x1 - x0) * (y1 - y0) / res**2
    if n_cells > 4e8:
        raise MappingInputError(
            f"grid of {n_cells:.3g} cells is too large; give a coarser 'resolution' or an 'extent'"
        )
    return GridSpec.covering(x0, y0, x1, y1, res)


#: Cones per call of the compiled kernel when shadowing (bounds the shadow-limit table,
#: ``chunk x 512`` float32 = 8 MB).
_SHADOW_CHUNK = 4096
#: Largest number of shadow rays per cone.
SHADOW_RAYS_MAX = 512


def _arrays(cones: Cones, params: MappingParams) -> ConeArrays:
    """The cones as the kernels take them; every pass goes through here, so this is where
    the echo ranges are checked ascending: the occupied bands rely on it (a cell of band k
    that lies in an earlier band lies in band k-1)."""
    rg = np.ascontiguousarray(cones.ranges, dtype=np.float64)
    if rg.shape[1] > 1 and not np.all((rg[:, 1:] >= rg[:, :-1]) | np.isposinf(rg[:, 1:])):
        raise MappingInputError("each cone's echo ranges must be ascending (inf padding last)")
    return ConeArrays(
        x=np.ascontiguousarray(cones.x, dtype=np.float64),
        y=np.ascontiguousarray(cones.y, dtype=np.float64),
        theta=np.ascontiguousarray(cones.theta, dtype=np.float64),
        ranges=rg,
        r_free=free_radius(rg, params),
    )


def _no_echo_range(params: MappingParams) -> float:
    if params.no_echo_range is None:
        return params.z_max
    return min(params.z_max, params.no_echo_range)


def free_radius(ranges: np.ndarray, params: MappingParams) -> np.ndarray:
    """The free radius of each cone, (n,) float64, m: the free region (before
    shadowing) is ``0 < r <= r_free`` inside the wedge, with ``r_free`` the first echo's
    range less ``alpha / 2`` (the start of its occupied band), or, for a cone without an
    echo, ``no_echo_range`` (at most ``z_max``). ``ranges``: (n, K) m, ascending, ``inf``
    where absent (as :class:`Cones`)."""
    z1 = ranges[:, 0] if ranges.shape[1] else np.full(ranges.shape[0], np.inf)
    return np.ascontiguousarray(np.where(z1 < np.inf, z1 - 0.5 * params.alpha,
                                         _no_echo_range(params)))  # fmt: skip


def _frame(grid: GridSpec) -> GridFrame:
    return GridFrame(float(grid.origin[0]), float(grid.origin[1]), float(grid.resolution))


def _model(params: MappingParams) -> InverseModel:
    assert params.beta is not None and params.sigma is not None
    return InverseModel(
        beta=params.beta, z_max=params.z_max, alpha=params.alpha, sigma=params.sigma,
        l_occ=params.l_occ, l_free=params.l_free, l0=params.l0, lmin=params.clamp_min,
        lmax=params.clamp_max,
    )  # fmt: skip


def occupied_evidence(grid: GridSpec, cones: Cones, params: MappingParams) -> np.ndarray:
    """Shadow pass 1: the sum of every cone's occupied increments (the Gaussian bands of
    the inverse sensor model), a float32 grid without ``l0`` and without clamping. It does
    not depend on the order of the cones (up to float32 rounding)."""
    from ._kernel import occupied_evidence as kernel

    ev = np.zeros(grid.shape, dtype=np.float32)
    kernel(ev, _frame(grid), _arrays(cones, params), _model(params))
    return ev


def shadow_limits(
    evidence: np.ndarray,
    grid: GridSpec,
    cones: Cones,
    params: MappingParams,
    *,
    reflectors: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Shadow pass 2a: per cone, the free limit of each ray bin, ``(tab, nk)``:
    ``tab[c, :nk[c]]`` float32 (m; ``inf`` = not shadowed). See
    :func:`ogm._shadow_kernel.shadow_limits`. ``reflectors``: the
    :func:`ogm._shadow_kernel.reflector_cells` of ``evidence`` (computed when not given)."""
    from ._shadow_kernel import reflector_cells
    from ._shadow_kernel import shadow_limits as kernel

    assert params.beta is not None
    arrays = _arrays(cones, params)
    ev = np.ascontiguousarray(evidence, dtype=np.float32)
    if reflectors is None:
        reflectors = reflector_cells(ev, params.shadow_evidence)
    return kernel(
        ev, reflectors, _frame(grid), arrays, params.beta, 0.5 * params.alpha,
        params.shadow_evidence, SHADOW_RAYS_MAX,
    )  # fmt: skip


def apply_cones_to_grid(
    log_odds: np.ndarray,
    grid: GridSpec,
    cones: Cones,
    params: MappingParams,
    *,
    evidence: np.ndarray | None = None,
    occupied: bool = True,
) -> int:
    """Run the compiled kernel over ``cones`` (in place); returns the cell updates.

    ``occupied=False`` applies the free sweeps alone (the occupied bands add 0): the
    free pass of the wall model, whose occupied cells are its walls.

    With ``params.shadowing`` (the default) the free region of each cone stops at the
    first cell of ``evidence`` >= ``params.shadow_evidence`` along each ray (less
    ``alpha / 2``); ``evidence`` defaults to :func:`occupied_evidence` of ``cones``. The
    cones are applied in order (Algorithm 1); without shadowing this is the free rule of
    docs/mapping.md, section 2.
    """
    from ._kernel import apply_cones

    assert params.beta is not None and params.sigma is not None
    if log_odds.dtype != np.float32 or log_odds.shape != grid.shape:
        raise MappingInputError("log_odds must be a float32 array of the grid's shape")
    if not log_odds.flags.c_contiguous:
        raise MappingInputError("log_odds must be C-contiguous")
    if params.shadowing:
        if evidence is None:
            evidence = occupied_evidence(grid, cones, params)
        elif evidence.shape != grid.shape:
            raise MappingInputError("evidence must have the grid's shape")
    arrays = _arrays(cones, params)
    n = arrays.x.size
    step = _SHADOW_CHUNK if params.shadowing else max(1, n)
    reflectors = None
    if params.shadowing:
        from ._shadow_kernel import reflector_cells

        assert evidence is not None
        evidence = np.ascontiguousarray(evidence, dtype=np.float32)
        reflectors = reflector_cells(evidence, params.shadow_evidence)
    frame, model = _frame(grid), _model(params)
    if not occupied:
        model = model._replace(l_occ=0.0)
    total = 0
    for a in range(0, n, step):
        b = min(n, a + step)
        part = ConeArrays(*(v[a:b] for v in arrays))
        if params.shadowing:
            assert evidence is not None
            tab, nk = shadow_limits(
                evidence, grid, Cones(part.x, part.y, part.theta, part.ranges), params,
                reflectors=reflectors,
            )  # fmt: skip
        else:
            tab = np.zeros((b - a, 1), dtype=np.float32)
            nk = np.ones(b - a, dtype=np.int64)
        total += int(apply_cones(log_odds, frame, part, model, params.shadowing, tab, nk))
    return total


def map_layers(
    table: EchoTable,
    cones: Cones,
    params: MappingParams,
    *,
    z_ref: float,
    edge_units: bool,
    grid_of: Callable[[EchoTable, WallSet], GridSpec],
) -> tuple[EchoTable, GridSpec, np.ndarray, int, Walls]:
    """The map of an echo table and its cones, the part of :func:`build_map` after the
    echoes: label the echoes and find the walls (:func:`ogm.wall_model.extract_walls`),
    then the log-odds of ``params.model`` on the grid ``grid_of(labelled echoes,
    walls)``. Returns (labelled echoes, grid, log-odds, cell updates, walls).
    ``params`` resolved; ``z_ref`` m, the reference echo's distance; ``edge_units``:
    amplitudes re a free edge's echo (:func:`ogm.echoes.normalisation` not "direct").
    :class:`ogm.online.OnlineMapper` calls it with its fixed grid."""
    from .wall_model import extract_walls

    p = params
    found = extract_walls(table, cones, p, z_ref=z_ref, edge_units=edge_units)
    table = dataclasses.replace(table, label=found.labels)
    grid = grid_of(table, found)
    if p.model == "cone":
        log_odds = grid.zeros(p.l0)
        n = apply_cones_to_grid(log_odds, grid, cones, p)
        walls = fit_walls(log_odds, grid)
    else:
        log_odds, n = _wall_log_odds(grid, cones, found.segments, found.walls, p)
        walls = Walls.from_segments(found.segments, [w.support.size for w in found.walls],
                                    [w.residual for w in found.walls])  # fmt: skip
    return table, grid, log_odds, n, walls


def build_map(
    ds: Dataset, params: MappingParams | None = None, *, echoes: EchoTable | None = None
) -> OccupancyMap:
    """Extract echoes (unless given) and build the log-odds map of a dataset.

    ``params.model`` picks the inverse sensor model: "wall" (default,
    :mod:`ogm.wall_model`) or "cone" (the paper's Algorithm 2, as before the wall model).
    Both label the echoes (:mod:`ogm.echo_labels`, the wall model's classification).

    Parameters
    ----------
    ds : Dataset
    params : MappingParams, optional
        Default :meth:`MappingParams.from_dataset`.
    echoes : EchoTable, optional
        Use these echoes instead of extracting them.

    Returns
    -------
    OccupancyMap
    """
    p = (params or MappingParams.from_dataset(ds)).resolved(ds)
    table = echoes if echoes is not None else extract_echoes(ds, p)
    cones = cones_of(ds, table, p)

    def grid_of(labelled: EchoTable, found: WallSet) -> GridSpec:
        if p.model == "cone":
            return grid_for(ds, labelled, p)
        return _wall_grid(ds, found.segments, found.points, p)

    table, grid, log_odds, n, walls = map_layers(
        table, cones, p, z_ref=_reference_distance(ds),
        edge_units=normalisation(ds, p) != "direct", grid_of=grid_of,
    )  # fmt: skip
    attrs = p.as_attrs()
    attrs["cell_updates"] = n
    return OccupancyMap(
        log_odds=log_odds,
        grid=grid,
        echoes=table,
        params=attrs,
        source_dataset=os.path.abspath(ds.path),
        source_sha256=sha256_of(ds.path),
        walls=walls,
    )


def _reference_distance(ds: Dataset) -> float:
    """m, distance of the reference echo's edge (the amplitude unit, docs/design.md)."""
    return float(ds.attrs.get("reference_distance", 1.0))


def _wall_grid(
    ds: Dataset, segments: np.ndarray, points: np.ndarray, params: MappingParams
) -> GridSpec:
    """The wall model's grid: ``params.extent``, else the box of the believed generator
    positions, the walls' ends and the point reflectors plus ``margin``, origin snapped
    to the resolution (what the map shows; free sweeps beyond it are clipped)."""
    if params.extent is not None:
        return _grid_of(params.extent, params)
    gx, gy = _generator_positions(ds)
    xs = np.concatenate([gx, segments[:, 0], segments[:, 2], points[:, 0]])
    ys = np.concatenate([gy, segments[:, 1], segments[:, 3], points[:, 1]])
    # at most the generators' box grown by z_max (the budget's, ogm.budget): a corner's
    # reach or a point's fit may go a little beyond the echoes
    reach = params.z_max
    xs = np.clip(xs, gx.min() - reach, gx.max() + reach)
    ys = np.clip(ys, gy.min() - reach, gy.max() + reach)
    m = params.margin
    box = (float(xs.min()) - m, float(ys.min()) - m, float(xs.max()) + m, float(ys.max()) + m)
    return _grid_of(box, params)


def _wall_log_odds(
    grid: GridSpec, cones: Cones, segments: np.ndarray, walls: list[Wall], params: MappingParams
) -> tuple[np.ndarray, int]:
    """The wall model's grid: the free sweeps of every cone, shadowed by the walls
    (:func:`apply_cones_to_grid` without occupied bands), plus the walls' occupied
    bands (:func:`ogm.wall_model.paint_walls`), clamped. Returns (log-odds, updates)."""
    from .wall_model import paint_walls

    support = np.asarray([w.support.size for w in walls], dtype=np.int64)
    occ = paint_walls(grid.shape, grid.origin, grid.resolution, segments, support, params)
    evidence = np.where(occ > 0, np.float32(params.shadow_evidence), np.float32(0))
    l0 = params.l0
    free = params
    if l0 != 0.0:
        # the free pass about a prior of 0 (bounds shifted by l0), l0 added after: the
        # kernel's occupied bands (here of zero weight) would otherwise take l0 off
        # every echo's arc (Algorithm 1 adds "inc - l0" there)
        free = dataclasses.replace(
            params, p_prior=0.5, clamp_min=params.clamp_min - l0, clamp_max=params.clamp_max - l0
        )
    log_odds = grid.zeros(0.0 if l0 != 0.0 else l0)
    n = apply_cones_to_grid(log_odds, grid, cones, free, evidence=evidence, occupied=False)
    if l0 != 0.0:
        log_odds += np.float32(l0)
    np.clip(log_odds + occ, params.clamp_min, params.clamp_max, out=log_odds)
    return log_odds, n + int(np.count_nonzero(occ))


def map_file(
    dataset_path: str | os.PathLike[str],
    map_path: str | os.PathLike[str],
    *,
    params: MappingParams | None = None,
    png: str | os.PathLike[str] | None = None,
    ros_prefix: str | os.PathLike[str] | None = None,
    model: str | None = None,
) -> OccupancyMap:
    """Read a dataset, build its map and write ``map_path`` (and a PNG, a ROS map).
    ``model``: the inverse sensor model when ``params`` is not given (default "wall").

    Nothing of the dataset's ``truth`` is read: the PNG shows the map alone (``gwogm
    score --plots`` draws it against the true geometry)."""
    from .plots import write_png
    from .rosmap import write_ros_map

    ds = read_dataset(dataset_path)
    if params is None:
        params = MappingParams.from_dataset(ds, model=model)
    elif model is not None:
        params = dataclasses.replace(params, model=model)
    m = build_map(ds, params)
    write_map(m, map_path)
    if png is not None:
        write_png(m, png)
    if ros_prefix is not None:
        write_ros_map(m, ros_prefix)
    return m
