"""The mapper one pose at a time: :class:`OnlineMapper` (docs/mapping.md, "Online mapping").

``update(measurement)`` does one pose's work: the echoes of that pose's A-scans
(:func:`ogm.extract_echoes` on a one-pose dataset; every A-scan is processed on its own,
so they are the batch's echoes), its cones (:func:`ogm.mapping.cones_of`), and the cone
model's update of the *live* grid with those cones alone. Two products:

- :attr:`OnlineMapper.live`: the log-odds the planner reads after every pose, updated in
  place by each pose's cones (the cone model of docs/mapping.md, section 2). Its
  reflector shadowing uses the occupied evidence of the poses measured so far (the batch
  map shadows with the evidence of every pose, later ones included, which no online map
  can know). Without shadowing it is exactly the batch cone map: the kernel applies the
  cones to each cell in measurement order either way (``tests/ogm/test_online.py``).
- :attr:`OnlineMapper.map` and :attr:`OnlineMapper.walls`: the map that ``build_map``
  makes of the same poses, bit for bit, with ``params.extent`` = the mapper's grid.
  The parts of the mapper that need every pose (the wall model's Hough accumulator over
  all echoes and its fits; the cone model's shadowing pass, whose evidence sums every
  cone) are run when the map is asked for, on the echoes and cones accumulated by the
  updates (:func:`ogm.mapping.map_layers`), and cached until the next update: the cost
  of one ask is the batch mapping of the echoes (no A-scan is kept or processed again).

The grid is fixed up front (:func:`grid_around`: an explicit extent, or the believed
start pose plus a stated reach), never from the plate outline; cells outside it are
clipped as in a batch map with ``extent``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from gwcore.dataset_file import DatasetContent
from gwcore.measurement import Measurement, measurements_dataset

from .echoes import ECHO_COLUMNS, EchoExtractor, EchoTable, normalisation
from .errors import MappingInputError
from .grid import GridSpec
from .mapfile import OccupancyMap
from .mapping import Cones, apply_cones_to_grid, cones_of, map_layers
from .params import MappingParams
from .walls import Walls

__all__ = ["OnlineMapper", "grid_around"]


def grid_around(
    x: float, y: float, reach: float, resolution: float
) -> tuple[GridSpec, tuple[float, float, float, float]]:
    """The grid of an online map: the square of half-side ``reach`` (m) about the
    believed start position ``(x, y)`` (m), origin snapped down to a multiple of
    ``resolution`` (m). Returns the grid and its extent (x0, y0, x1, y1), the
    ``params.extent`` that gives a batch map on the same grid."""
    if not (reach > 0 and resolution > 0):
        raise MappingInputError("grid reach and resolution must be positive")
    x0 = math.floor((x - reach) / resolution) * resolution
    y0 = math.floor((y - reach) / resolution) * resolution
    box = (x0, y0, x + reach, y + reach)
    return GridSpec.covering(*box, resolution), box


def _concat(tables: list[EchoTable]) -> EchoTable:
    cols = {k: np.concatenate([getattr(t, k) for t in tables]) for k in ECHO_COLUMNS}
    return EchoTable.from_columns(cols)


def _concat_cones(parts: list[Cones]) -> Cones:
    return Cones(
        x=np.concatenate([c.x for c in parts]),
        y=np.concatenate([c.y for c in parts]),
        theta=np.concatenate([c.theta for c in parts]),
        ranges=np.concatenate([c.ranges for c in parts]),
    )


class OnlineMapper:
    """Map measurements as they come (module docstring).

    Parameters
    ----------
    params : MappingParams
        Unresolved parameters are resolved from ``header`` (as from a dataset);
        ``params.extent``, if given, must be ``grid``'s.
    grid : GridSpec
        The fixed grid (e.g. :func:`grid_around`); its resolution must be
        ``params.resolution``.
    header : DatasetContent
        The sensor's constants (``gwsim.Sensor.header``, or a measured dataset's).
    live_grid : GridSpec, optional
        The grid of :attr:`live` (default ``grid``), e.g. a coarser planning grid. On a
        grid coarser than ``alpha / 1.5`` the live occupied bands are widened to 1.5
        cells (``alpha = 1.5 * resolution``), so that a band cannot fall between cell
        centres; on ``grid`` itself (1 mm, alpha 5 mm) nothing changes.
    live_no_echo_range : float, optional
        m, the free sweep of a cone without an echo on the live grid (default the
        mapping parameter ``no_echo_range``): a planner may want less, since a beam
        that meets an edge obliquely hears no echo and sweeps free beyond it.
    vouch_beyond : float, optional
        m. When given, :attr:`vouched` is kept too: the cells that a cone whose first
        echo lies beyond this range swept on its way to that echo (the wave went there
        and came back from farther), on the live grid. Cones without an echo, or whose
        first echo is nearer (inside the blind zone of the direct signal, where an
        edge's echo is lost or displaced), vouch for nothing. What a planner can take
        as plate for certain, where :attr:`live` also holds the free sweeps of beams
        that heard nothing.
    live_shadowing : bool, optional
        Shadow the live grid's free sweeps behind the reflectors known so far (default
        the mapping parameter ``shadowing``). False leaves :attr:`live` exactly the batch
        cone map without shadowing and costs a fraction of the update.
    """

    def __init__(
        self,
        params: MappingParams,
        grid: GridSpec,
        header: DatasetContent,
        *,
        live_grid: GridSpec | None = None,
        live_no_echo_range: float | None = None,
        vouch_beyond: float | None = None,
        live_shadowing: bool | None = None,
    ) -> None:
        if abs(grid.resolution - params.resolution) > 1e-12 * params.resolution:
            raise MappingInputError(
                f"grid resolution {grid.resolution} m differs from the mapping parameter "
                f"'resolution' {params.resolution} m"
            )
        self.header = header
        self.grid = grid
        self._first: Measurement | None = None
        self._params = params
        self.params: MappingParams | None = None  # resolved at the first update
        self.live_grid = grid if live_grid is None else live_grid
        self.live = self.live_grid.zeros(params.l0)
        self.evidence = np.zeros(self.live_grid.shape, dtype=np.float32)
        self._live_params: MappingParams | None = None
        self._live_no_echo = live_no_echo_range
        self._extractor: EchoExtractor | None = None
        self._vouch_beyond = vouch_beyond
        self._live_shadowing = live_shadowing
        #: Log-odds of the vouching sweeps (see ``vouch_beyond``); free cells are vouched.
        self.vouch = self.live_grid.zeros(0.0) if vouch_beyond is not None else None
        #: The occupied evidence of the opaque reflectors' echoes (see :attr:`opaque`).
        self.opaque_evidence = (
            np.zeros(self.live_grid.shape, dtype=np.float32) if vouch_beyond is not None else None
        )
        self._echoes: list[EchoTable] = []
        self._cones: list[Cones] = []
        self._map: OccupancyMap | None = None
        self._segments: np.ndarray | None = None
        self.cell_updates = 0

    @property
    def count(self) -> int:
        """Poses mapped so far."""
        return len(self._cones)

    def _one_pose(self, m: Measurement) -> tuple[EchoTable, Cones, Cones | None]:
        ds = measurements_dataset(self.header, [dataclasses.replace(m, index=0)])
        if self.params is None:
            self.params = self._params.resolved(ds)
            alpha = max(self.params.alpha, 1.5 * self.live_grid.resolution)
            self._live_params = dataclasses.replace(self.params, alpha=alpha)
            if self._live_no_echo is not None:
                self._live_params = dataclasses.replace(
                    self._live_params, no_echo_range=self._live_no_echo
                )
            if self._live_shadowing is not None:
                self._live_params = dataclasses.replace(
                    self._live_params, shadowing=self._live_shadowing
                )
            self._edge_units = normalisation(ds, self.params) != "direct"
            self._z_ref = float(ds.attrs.get("reference_distance", 1.0))
            # the extraction's constants (gates, reference, band plan) come from the
            # header alone, so one extractor serves every pose: what extract_echoes
            # would build for each one-pose dataset, built once
            self._extractor = EchoExtractor(ds, self.params)
        p = self.params
        assert self._extractor is not None
        echoes = self._extractor.extract(ds.ascan[:], first_pose=0, poses=ds.pose)
        cones = cones_of(ds, echoes, p)
        opaque = None
        if self.vouch is not None:
            # the echoes of opaque reflectors (the wall model's rule, range-compensated
            # amplitude re a free edge's at least wall_opaque_amplitude): edges and holes,
            # not welds, which a crawler drives over
            from .wall_model import compensated_amplitude

            keep = np.ones(len(echoes), dtype=bool)
            if self._edge_units:
                amp = compensated_amplitude(echoes.amplitude, echoes.range, self._z_ref)
                keep = amp >= p.wall_opaque_amplitude
            cols = {k: v[keep] for k, v in echoes.columns().items()}
            opaque = cones_of(ds, EchoTable.from_columns(cols), p)
        pose = np.full(len(echoes), self.count, dtype=echoes.pose.dtype)
        return dataclasses.replace(echoes, pose=pose), cones, opaque

    def update(self, measurement: Measurement) -> int:
        """Map one more pose; returns the live grid's cell updates of this pose."""
        echoes, cones, opaque = self._one_pose(measurement)
        p = self._live_params
        assert p is not None
        g = self.live_grid
        if p.shadowing:
            self._add_evidence(self.evidence, cones, p)
        if opaque is not None:
            assert self.opaque_evidence is not None
            self._add_evidence(self.opaque_evidence, opaque, p)
        n = apply_cones_to_grid(
            self.live, g, cones, p, evidence=self.evidence if p.shadowing else None
        )
        if self.vouch is not None:
            self._vouch_update(cones, p)
        self._echoes.append(echoes)
        self._cones.append(cones)
        self._map = None
        self._segments = None
        self.cell_updates += n
        return n

    def _add_evidence(self, grid: np.ndarray, cones: Cones, p: MappingParams) -> None:
        """Add the occupied bands of ``cones`` to the float32 live-grid ``grid``."""
        from ._kernel import occupied_evidence
        from .mapping import _arrays, _frame, _model

        occupied_evidence(grid, _frame(self.live_grid), _arrays(cones, p), _model(p))

    def _vouch_update(self, cones: Cones, p: MappingParams) -> None:
        assert self.vouch is not None and self._vouch_beyond is not None
        first = cones.ranges[:, 0] if cones.ranges.shape[1] else np.full(len(cones.x), np.inf)
        keep = first > self._vouch_beyond
        if not keep.any():
            return
        # only the free sweep matters: each kept cone up to its first echo, no shadowing
        # (the cone stops at its own first echo), no sweep without an echo
        vp = dataclasses.replace(p, shadowing=False, no_echo_range=0.0)
        sub = Cones(x=cones.x[keep], y=cones.y[keep], theta=cones.theta[keep],
                    ranges=cones.ranges[keep, :1])  # fmt: skip
        apply_cones_to_grid(self.vouch, self.live_grid, sub, vp)

    @property
    def vouched(self) -> np.ndarray:
        """bool (live grid): cells vouched for as plate (``vouch_beyond``); all False
        when not kept."""
        if self.vouch is None:
            return np.zeros(self.live_grid.shape, dtype=bool)
        assert self.params is not None
        # at least half of one cone's free update (l_free at the cone's axis)
        return np.asarray(self.vouch) <= -0.5 * self.params.l_free

    @property
    def opaque(self) -> np.ndarray:
        """bool (live grid): cells where the occupied evidence of the echoes of opaque
        reflectors (range-compensated amplitude re a free edge's at least
        ``wall_opaque_amplitude``: edges and holes, not welds) reaches half of one
        echo's peak ``l_occ``. Later free sweeps do not lower it (a beam that meets an
        edge obliquely sweeps free across it); kept with ``vouch_beyond``, else all
        False."""
        if self.params is None or self.opaque_evidence is None:
            return np.zeros(self.live_grid.shape, dtype=bool)
        return np.asarray(self.opaque_evidence) >= 0.5 * self.params.l_occ

    @property
    def echoes(self) -> EchoTable:
        """Every echo so far (unlabelled; :attr:`map` has them labelled)."""
        if not self._echoes:
            raise MappingInputError("no pose mapped yet")
        return _concat(self._echoes)

    @property
    def map(self) -> OccupancyMap:
        """The batch map of the poses so far (``build_map`` with ``extent`` = the grid),
        computed on first ask after an update. Its ``source_dataset`` and
        ``source_sha256`` are empty until the caller sets them (``dataclasses.replace``)
        for the dataset file the measurements were written to."""
        if self._map is None:
            p = self.params
            if p is None:
                raise MappingInputError("no pose mapped yet")
            box = self.grid.extent
            fixed = dataclasses.replace(p, extent=p.extent or box)
            table, grid, log_odds, n, walls = map_layers(
                self.echoes, _concat_cones(self._cones), fixed, z_ref=self._z_ref,
                edge_units=self._edge_units, grid_of=lambda t, f: self.grid,
            )  # fmt: skip
            attrs = fixed.as_attrs()
            attrs["cell_updates"] = n
            self._map = OccupancyMap(
                log_odds=log_odds, grid=grid, echoes=table, params=attrs,
                source_dataset="", source_sha256="", walls=walls,
            )  # fmt: skip
        return self._map

    def wall_segments(self) -> np.ndarray:
        """(n, 4) m, the wall model's segments of the echoes so far
        (:func:`ogm.wall_model.extract_walls`, without the grid), cached until the next
        update; what a planner can take for the plate's edges between two maps."""
        if self._segments is None:
            from .wall_model import extract_walls

            p = self.params
            if p is None:
                raise MappingInputError("no pose mapped yet")
            found = extract_walls(
                self.echoes, _concat_cones(self._cones), p, z_ref=self._z_ref,
                edge_units=self._edge_units,
            )  # fmt: skip
            self._segments = np.asarray(found.segments, dtype=np.float64).reshape(-1, 4)
        return self._segments

    @property
    def walls(self) -> Walls | None:
        """The walls of :attr:`map`."""
        return self.map.walls
