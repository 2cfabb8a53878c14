"""The ogm cone kernel on the ``paper-fea-plate-v1`` map at 1 mm, against two peers.

- ``seconds``: the log-odds update of every cone of the dataset
  (``ogm.mapping.apply_cones_to_grid``, the numba kernel, all threads) on a fresh grid,
  with reflector shadowing (the default: occupied evidence, shadow limits and the update,
  each timed apart in ``phases_s``); echo extraction is timed apart (``echo_s``) and not
  included. ``whole_map_s``: echo extraction, cones and the shadowed update together, the
  map as ``gwogm map`` computes it without its file output (issue 4: <= 2 s); both after
  a warm-up call (numba start-up), medians of the repeats. ``no_shadow_*``: the same
  with ``shadowing=False``; ``one_thread_*``: the shadowed map on one thread.
- ``naive``: the paper's Algorithm 1 taken literally: for every measurement, the
  inverse sensor model (``ogm.sensor_model.inverse_sensor_model``, vectorised NumPy) on
  *every* cell of the grid, then ``l <- clamp(l + inc - l0)`` on the cells it changes.
  It is timed on an evenly spaced subset of the cones (``NAIVE_CONES``) and scaled to
  all of them (its cost per cone does not depend on the cone: every cell is visited).
- ``stream``: ``numpy.add(a, b, out=a)`` over float32 grids of the map's shape, as many
  cells as the kernel updates (``cell_updates``), i.e. the memory-bandwidth floor.

Ratios are medians of per-repeat ratios with the two programs alternating.
"""

from __future__ import annotations

import math
import statistics
import time
from typing import Any

import numpy as np

from ._data import fea_dataset
from ._util import median_ratio, paired, timed

__all__ = ["run"]

REPEATS = 7
NAIVE_REPEATS = 3
#: Cones of the literal Algorithm 1 actually run (scaled to all cones).
NAIVE_CONES = 16


def _naive(lo: np.ndarray, xc: np.ndarray, yc: np.ndarray, cones: Any, idx: Any, p: Any) -> None:
    """Algorithm 1 over every cell for each cone in ``idx``, in place on ``lo``."""
    from ogm.sensor_model import UNKNOWN, inverse_sensor_model

    for i in idx:
        dx, dy = xc - cones.x[i], yc - cones.y[i]
        r = np.sqrt(dx * dx + dy * dy)
        phi = np.arctan2(dy, dx) - cones.theta[i]
        phi = phi - 2.0 * math.pi * np.floor((phi + math.pi) / (2.0 * math.pi))
        ranges = [float(z) for z in cones.ranges[i] if np.isfinite(z)]
        inc, state = inverse_sensor_model(
            r,
            phi,
            ranges,
            beta=p.beta,
            z_max=p.z_max,
            alpha=p.alpha,
            sigma=p.sigma,
            l_occ=p.l_occ,
            l_free=p.l_free,
        )
        seen = state != UNKNOWN
        new = np.clip(lo[seen].astype(np.float64) + inc[seen] - p.l0, p.clamp_min, p.clamp_max)
        lo[seen] = new.astype(np.float32)


def run(*, quick: bool = False) -> dict[str, Any]:
    import dataclasses

    import numba

    from ogm import MappingParams, extract_echoes, read_dataset
    from ogm.mapping import (
        apply_cones_to_grid,
        cones_of,
        grid_for,
        occupied_evidence,
        shadow_limits,
    )

    ds = read_dataset(fea_dataset())
    p = MappingParams.from_dataset(ds).resolved(ds)
    reps = 3 if quick else REPEATS
    # the whole map as `gwogm map` computes it (echo extraction, cones, the shadowed
    # grid update; no file output): after one warm-up call, which pays numba's start-up
    # (loading the compiled echo and cone kernels from the cache), median of the repeats
    echoes = extract_echoes(ds, p)
    grid = grid_for(ds, echoes, p)
    apply_cones_to_grid(grid.zeros(p.l0), grid, cones_of(ds, echoes, p), p)
    t_echoes: list[float] = []
    t_whole: list[float] = []
    for _ in range(reps):
        t0 = time.perf_counter()
        echoes = extract_echoes(ds, p)
        t1 = time.perf_counter()
        cones = cones_of(ds, echoes, p)
        apply_cones_to_grid(grid.zeros(p.l0), grid, cones, p)
        t_whole.append(time.perf_counter() - t0)
        t_echoes.append(t1 - t0)
    t_echo = statistics.median(t_echoes)
    n_cells = grid.shape[0] * grid.shape[1]

    fresh = grid.zeros(p.l0)
    updates = apply_cones_to_grid(fresh.copy(), grid, cones, p)  # compile / load the kernel
    passes = max(1, math.ceil(updates / n_cells))
    a = grid.zeros(0.0)
    b = grid.zeros(1e-7)

    n_naive = 1 if quick else NAIVE_REPEATS
    grids = [fresh.copy() for _ in range(4 * reps + n_naive + 2)]  # a fresh grid per call

    def ogm_once() -> None:
        apply_cones_to_grid(grids.pop(), grid, cones, p)

    def stream_once() -> None:
        for _ in range(passes):
            np.add(a, b, out=a)

    t_ogm, t_stream = paired(ogm_once, stream_once, repeats=reps)
    scale = updates / (passes * n_cells)  # stream time of exactly ``updates`` cells
    t_stream = [t * scale for t in t_stream]

    xc, yc = grid.cell_centres()
    idx = np.linspace(0, len(cones) - 1, min(NAIVE_CONES, len(cones))).round().astype(int)
    lo_naive = grid.zeros(p.l0)
    t_naive_sub, t_ogm2 = paired(
        lambda: _naive(lo_naive, xc, yc, cones, idx, p),
        ogm_once,
        repeats=n_naive,
        warmup=0,
    )
    t_naive = [t * len(cones) / len(idx) for t in t_naive_sub]
    seconds = statistics.median(t_ogm)

    # the passes of the shadowed map, and the map without shadowing
    ev = occupied_evidence(grid, cones, p)
    phases: dict[str, list[float]] = {"evidence": [], "limits": [], "update": []}
    for _ in range(reps):
        phases["evidence"].append(timed(lambda: occupied_evidence(grid, cones, p)))
        phases["limits"].append(timed(lambda: shadow_limits(ev, grid, cones, p)))
        t_all = timed(lambda: apply_cones_to_grid(grids.pop(), grid, cones, p, evidence=ev))
        phases["update"].append(t_all - phases["limits"][-1])
    p_off = dataclasses.replace(p, shadowing=False)
    updates_off = apply_cones_to_grid(fresh.copy(), grid, cones, p_off)
    t_off = []
    for _ in range(reps):
        t_off.append(timed(lambda: apply_cones_to_grid(grids.pop(), grid, cones, p_off)))
    seconds_off = statistics.median(t_off)
    # one thread (a figure that a shared machine disturbs less than the all-thread one)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        t_one = [
            timed(lambda: apply_cones_to_grid(grids.pop(), grid, cones, p)) for _ in range(reps)
        ]
    finally:
        numba.set_num_threads(threads)
    seconds_one = statistics.median(t_one)
    row = {
        "cell_updates": int(updates),
        "seconds": seconds,
        "cell_updates_per_s": updates / seconds,
        "naive_ratio": median_ratio(t_naive, t_ogm2),
        "stream_ratio": median_ratio(t_ogm, t_stream),
        "grid_shape": list(grid.shape),
        "cones": len(cones),
        "naive_s_scaled": statistics.median(t_naive),
        "naive_cones_timed": len(idx),
        "stream_s": statistics.median(t_stream),
        "echo_s": t_echo,
        "whole_map_s": statistics.median(t_whole),
        "repeats": reps,
        "threads": threads,
        "one_thread_seconds": seconds_one,
        "one_thread_cell_updates_per_s": updates / seconds_one,
        "phases_s": {k: statistics.median(v) for k, v in phases.items()},
        "no_shadow_cell_updates": int(updates_off),
        "no_shadow_seconds": seconds_off,
        "no_shadow_cell_updates_per_s": updates_off / seconds_off,
    }
    print(
        f"  ogm: {updates:.3e} cell updates in {seconds * 1e3:.1f} ms "
        f"({row['cell_updates_per_s']:.2e}/s), naive x{row['naive_ratio']:.0f}, "
        f"stream ratio {row['stream_ratio']:.2f}; without shadowing {updates_off:.3e} in "
        f"{seconds_off * 1e3:.1f} ms ({row['no_shadow_cell_updates_per_s']:.2e}/s); "
        f"echo extraction {t_echo:.2f} s, whole map {row['whole_map_s']:.2f} s",
        flush=True,
    )
    return row
