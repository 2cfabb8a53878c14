"""Peak memory of ``gwogm simulate`` and ``gwogm map`` against the number of poses.

A 12 x 12 m plate, a serpentine path of ten 9 m rows 1 m apart (99 m) sampled every
9.9 mm (10 001 poses), one arrangement, a 0.2 ms record (2 000 samples), max_order 1:
the per-pose work is small, so what grows with the pose count (queued results, truth
rows, the writer) dominates. The small run covers the first row only, at the same step
(911 poses). Both as subprocesses with two workers; a flat memory shows as
``peak_rss_mb`` ~ ``peak_rss_mb_small``. The big run is repeated with the dask executor
(``peak_rss_mb_dask``), whose bounded window of tasks in flight is the comparison for
the process pool's unbounded ``imap`` queue.

Each dataset of the process pool is then mapped, ``gwogm map OUT.h5 -o MAP.h5
--resolution 0.01 --extent 0,0,12,12`` (the same 1200 x 1200 grid for both, so that
only the number of poses differs): ``map_peak_rss_mb`` against ``map_peak_rss_mb_small``
shows whether the mapper streams its A-scans, and ``map_over_ascan_bytes`` is the big
map's peak over the dataset's A-scan bytes.
"""

from __future__ import annotations

from typing import Any

from ._data import scratch
from ._util import gwogm, run_child

__all__ = ["run", "scenario_toml"]

_TOML = """
id = "bench-memory-{tag}-v1"
title = "benchmark: many poses on a big plate, short record"
[plate]
outline = [[0.0, 0.0], [12.0, 0.0], [12.0, 12.0], [0.0, 12.0]]
[acquisition]
duration = 0.2e-3
max_order = 1
[robot]
arrangements_deg = [0.0]
step = 0.0099
path = {path}
"""


def _serpentine(rows: int) -> list[list[float]]:
    pts: list[list[float]] = []
    for k in range(rows):
        y = 1.0 + k
        xs = (1.5, 10.5) if k % 2 == 0 else (10.5, 1.5)
        pts += [[xs[0], y], [xs[1], y]]
    return pts


def scenario_toml(rows: int, tag: str) -> str:
    """The benchmark scenario with ``rows`` rows of its serpentine path."""
    return _TOML.format(tag=tag, path=_serpentine(rows))


_DASK = """
import scenarios, sys, warnings
from gwsim import simulate_dataset
if __name__ == "__main__":
    warnings.simplefilter("ignore")
    s = scenarios.load(sys.argv[1])
    simulate_dataset(s, sys.argv[2], workers=2, progress=False, executor="dask")
"""


#: ``gwogm map`` options of the memory runs: the same grid for every pose count.
MAP_OPTIONS = ("--resolution", "0.01", "--extent", "0,0,12,12")


def _map_peak(data: Any) -> tuple[float, float]:
    """Peak RSS (MB) of ``gwogm map`` on ``data`` and the dataset's A-scan MB."""
    import h5py

    with h5py.File(data, "r") as f:
        ascan_mb = f["ascan"].size * f["ascan"].dtype.itemsize / 2**20
    out = data.with_suffix(".map.h5")
    r = run_child([gwogm(), "map", str(data), "-o", str(out), *MAP_OPTIONS])
    if r.returncode != 0:
        raise RuntimeError(f"gwogm map failed ({r.returncode}): {r.stderr}")
    out.unlink()
    return r.peak_rss_mb, ascan_mb


def _measure(rows: int, tag: str, *, dask: bool = False, mapped: bool = False) -> tuple[int, Any]:
    import sys

    import scenarios

    d = scratch()
    toml = d / f"memory-{tag}.toml"
    toml.write_text(scenario_toml(rows, tag))
    n = len(scenarios.robot_poses(scenarios.load(str(toml)).robot))
    out = d / f"memory-{tag}.h5"
    if dask:
        script = d / "memory_dask.py"
        script.write_text(_DASK)
        r = run_child([sys.executable, str(script), str(toml), str(out)])
    else:
        r = run_child([gwogm(), "simulate", str(toml), "-o", str(out), "--workers", "2", "--quiet"])
    if r.returncode != 0:
        raise RuntimeError(f"gwogm simulate failed ({r.returncode}): {r.stderr}")
    size = out.stat().st_size / 2**20
    peaks = _map_peak(out) if mapped else (float("nan"), float("nan"))
    out.unlink()
    return n, (r, size, *peaks)


def run(*, quick: bool = False) -> dict[str, Any]:
    n_big, (big, size_big, map_big, ascan_big) = _measure(3 if quick else 10, "big", mapped=True)
    n_small, (small, size_small, map_small, _) = _measure(1, "small", mapped=True)
    _, (dk, _size, _, _) = _measure(3 if quick else 10, "big", dask=True)
    row = {
        "poses": n_big,
        "peak_rss_mb": big.peak_rss_mb,
        "peak_tree_rss_mb": big.peak_tree_rss_mb,
        "wall_s": big.wall_s,
        "file_mb": size_big,
        "poses_small": n_small,
        "peak_rss_mb_small": small.peak_rss_mb,
        "peak_tree_rss_mb_small": small.peak_tree_rss_mb,
        "wall_s_small": small.wall_s,
        "file_mb_small": size_small,
        "rss_growth_mb_per_1000_poses": (big.peak_rss_mb - small.peak_rss_mb)
        / ((n_big - n_small) / 1000.0),
        "peak_rss_mb_dask": dk.peak_rss_mb,
        "peak_tree_rss_mb_dask": dk.peak_tree_rss_mb,
        "wall_s_dask": dk.wall_s,
        "command": "gwogm simulate SCENARIO.toml -o OUT.h5 --workers 2 --quiet",
        "map_peak_rss_mb": map_big,
        "map_peak_rss_mb_small": map_small,
        "map_ascan_mb": ascan_big,
        "map_over_ascan_bytes": map_big / ascan_big,
        "map_command": "gwogm map OUT.h5 -o MAP.h5 " + " ".join(MAP_OPTIONS),
    }
    print(
        f"  memory: {n_big} poses peak RSS {big.peak_rss_mb:.0f} MB "
        f"(tree {big.peak_tree_rss_mb:.0f} MB, {big.wall_s:.1f} s); {n_small} poses "
        f"{small.peak_rss_mb:.0f} MB (tree {small.peak_tree_rss_mb:.0f} MB); dask "
        f"{dk.peak_rss_mb:.0f} MB (tree {dk.peak_tree_rss_mb:.0f} MB, {dk.wall_s:.1f} s); "
        f"map {map_big:.0f} MB ({n_big} poses) vs {map_small:.0f} MB ({n_small})",
        flush=True,
    )
    return row
