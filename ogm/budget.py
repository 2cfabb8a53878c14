"""The memory a map needs, estimated from the dataset header and the mapping parameters.

:func:`map_memory` counts what :func:`ogm.build_map` holds at once, in bytes, without
reading an A-scan: the blocks of A-scans in flight in echo extraction and the grid. The
command line compares it with a bound before it starts (``gwogm map --max-memory``).

- A block is ``BLOCK_POSES`` poses of (A, R, T) samples (:data:`ogm.echoes.BLOCK_POSES`,
  what :func:`ogm.echoes.extract_echoes` reads at a time); ``1 + PREFETCH`` blocks are
  alive at once, each as the float32 block read plus ``BASEBAND_ARRAYS`` complex128
  arrays of its A-scans at the baseband's ``M`` samples (:mod:`ogm.baseband`: the
  excitation correlation, the matched filter, the noise estimate's product and a
  temporary), and one batch of ``ogm.echoes._FFT_ROWS`` A-scans is transformed at a time
  (the float64 record, its spectrum and the two kept bands).
- The grid is the largest extent the map can have (:func:`ogm.mapping.map_extent`
  without echoes: the believed generator positions grown by ``z_max``, then by
  ``margin``; the grid of :func:`ogm.mapping.grid_for` holds the generator positions and
  the echoes' on-axis points, each less than ``z_max`` from its generator, plus
  ``margin``, so it is never larger), with ``GRID_ARRAYS`` float64 arrays of its cells
  (log-odds, evidence, shadow and per-arrangement work). Before any echo exists this is
  all that bounds the grid: 3.4 to 5.8 times the real one on the built-in plates (seed 0).
- The wall fit (:func:`ogm.walls.fit_memory`) runs after the cones, beside the float32
  log-odds; the larger of the two phases counts.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .echoes import BLOCK_POSES, PREFETCH

if TYPE_CHECKING:
    from .dataset import Dataset
    from .params import MappingParams

__all__ = [
    "BASEBAND_ARRAYS",
    "GRID_ARRAYS",
    "baseband_samples",
    "extraction_memory",
    "map_memory",
]

#: complex128 arrays of (A-scans of a block) x (baseband samples) alive per block.
BASEBAND_ARRAYS = 4
#: float64 arrays of the grid's size alive while the map is built.
GRID_ARRAYS = 6


def _grid(ds: Dataset, params: MappingParams) -> tuple[float, float, float]:
    """Cells, width and height (m) of the largest grid the map can have (one more cell
    each way than the box: :func:`ogm.mapping.grid_for` snaps its origin down by less
    than a cell)."""
    from .mapping import map_extent

    x0, y0, x1, y1 = map_extent(ds, params, grow=params.z_max)
    res = params.resolution
    w, h = abs(x1 - x0), abs(y1 - y0)
    return (w / res + 1) * (h / res + 1), w, h


def map_memory(ds: Dataset, params: MappingParams) -> int:
    """Bytes :func:`ogm.build_map` holds at once for ``ds`` and ``params``."""
    from .walls import fit_memory

    blocks = extraction_memory(ds, params)
    cells, w, h = _grid(ds, params)
    grid = cells * GRID_ARRAYS * 8
    walls = cells * 4 + fit_memory(cells, w, h)  # after the cones: the float32 log-odds
    return int(blocks + max(grid, walls) + tangent_memory(w, h, params))


def extraction_memory(ds: Dataset, params: MappingParams) -> int:
    """Bytes the echo extraction (:func:`ogm.echoes.extract_echoes`) holds at once: the
    blocks in flight and one batch of FFTs (the module docstring); flat in the number of
    poses."""
    from .echoes import _FFT_ROWS

    P, A, R, T = ds.ascan.shape
    n, m = baseband_samples(ds, params)
    rows = min(P, BLOCK_POSES) * A * R
    blocks = (1 + PREFETCH) * rows * (4 * T + BASEBAND_ARRAYS * 16 * m)
    return int(blocks + min(rows, _FFT_ROWS) * (8 * T + 16 * (n // 2 + 1) + 2 * 16 * m))


def tangent_memory(width: float, height: float, params: MappingParams) -> int:
    """Bytes of the wall model's tangent-line accumulator (:mod:`ogm.wall_model`, which
    runs for both models: it labels the echoes) on a map of ``width`` x ``height`` m:
    int64 cells of ``wall_angle_step`` x ``wall_range_step`` over every normal angle
    and a range of twice the data's half-diagonal plus ``z_max``, twice (the counts and
    one update's bincount)."""
    n_phi = 2 * math.pi / params.wall_angle_step
    n_rho = 2 * (0.5 * math.hypot(width, height) + params.z_max) / params.wall_range_step + 2
    return int(2 * 8 * n_phi * n_rho)


def baseband_samples(ds: Dataset, params: MappingParams) -> tuple[int, int]:
    """Samples of the padded FFT and of the baseband of ``ds`` (:func:`ogm.baseband.
    make_plan`), without the matched filter's template (no record is read): its length
    (the reference's, at most) is added to the padding, and the baseband keeps the
    excitation's decimation."""
    from .baseband import make_plan

    T = int(ds.ascan.shape[-1])
    plan = make_plan(T, ds.sample_rate, ds.excitation,
                     (params.band_low, params.band_high, params.filter_order))  # fmt: skip
    extra = 0 if ds.reference is None else int(np.asarray(ds.reference).size)
    n = plan.n + extra + plan.decimation
    return n, -(-n // plan.decimation)
