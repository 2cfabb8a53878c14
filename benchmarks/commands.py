"""Whole commands against their peers, as a user runs them (issue 18).

Every figure is a whole process (``benchmarks._util.run_child``: wall time, CPU of the
process tree, peak resident set), the command and its peer alternating A B, B A, ...
after one untimed call of each; times are medians, a ratio is the median of the
per-repeat ratios, ``*_each`` lists every repeat (the spread).

- ``simulate``: ``gwogm simulate paper-fea-plate-v1 --workers 1`` (1080 A-scans with
  every physics term) against :mod:`benchmarks.peers.pyroomacoustics_plate` (the same
  outline and hole, 1080 RIRs at order 3 and 10 MHz, written to HDF5 with the same
  filters). Target: ratio at most 1.0.
- ``map``: ``gwogm map DATA.h5 -o MAP.h5`` (the default wall model, and ``--model
  cone``) of that dataset against :mod:`benchmarks.peers.h5py_read` (read every A-scan).
  Targets: ratio at most 3; peak resident set at most twice the A-scan bytes.
- ``cold_start``: with an empty numba cache (``NUMBA_CACHE_DIR``), the warm-up that
  ``make install`` runs (``python -m eval.warmup``), then the first ``gwogm run
  paper-lab-plate-v1``; and the same first run with no warm-up (everything compiled on
  demand). Target: the first run after the install at most 30 s.
"""

from __future__ import annotations

import os
import shutil
import statistics
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._data import scratch
from ._util import ChildRun, alternate, checked, gwogm, median_ratio, run_child

__all__ = ["run", "sensor_positions"]

SCENARIO = "paper-fea-plate-v1"
COLD_SCENARIO = "paper-lab-plate-v1"
REPEATS = 5


def sensor_positions(scenario_id: str, path: Path) -> int:
    """Write the generator and receiver world positions of every pose and arrangement
    of ``scenario_id`` (the true sensor positions gwsim simulates), the outline and the
    hole to ``path`` (.npz) for the pyroomacoustics peer; returns the number of rooms."""
    import scenarios
    from gwsim.simulate import PoseSimulator

    s = scenarios.load(scenario_id)
    sim = PoseSimulator(s)
    gen, rxs = [], []
    for i in range(len(sim.poses)):
        for a in range(len(sim.arrangements)):
            _, g, r = sim.sensors(i, a)
            gen.append(g)
            rxs.append(r)
    np.savez(
        path,
        generator=np.array(gen),
        receivers=np.array(rxs),
        outline=np.array(s.plate.outline),
        hole=np.array(s.plate.holes[0]),
        order=s.acquisition.max_order,
        duration=s.acquisition.duration,
    )
    return len(gen)


def _pair(
    a: Sequence[str], b: Sequence[str], repeats: int, clean: Sequence[Path] = ()
) -> tuple[list[ChildRun], list[ChildRun]]:
    """Whole-process runs of ``a`` and ``b`` alternating, after one untimed call each."""

    def one(cmd: Sequence[str]) -> ChildRun:
        for p in clean:
            p.unlink(missing_ok=True)
        return checked(run_child(cmd), " ".join(cmd[:3]))

    return alternate(lambda: one(a), lambda: one(b), repeats=repeats)


def _summary(runs: Sequence[ChildRun], key: str) -> dict[str, Any]:
    wall = [r.wall_s for r in runs]
    return {
        f"{key}_wall_s": statistics.median(wall),
        f"{key}_wall_s_each": [round(x, 3) for x in wall],
        f"{key}_cpu_s": statistics.median(r.cpu_s for r in runs),
        f"{key}_peak_rss_mb": max(r.peak_rss_mb for r in runs),
    }


def _simulate(repeats: int) -> dict[str, Any]:
    tmp = scratch()
    sensors = tmp / "sensors.npz"
    rooms = sensor_positions(SCENARIO, sensors)
    data, rir = tmp / "sim.h5", tmp / "pra.h5"
    cmd = [gwogm(), "simulate", SCENARIO, "-o", str(data), "--workers", "1", "--quiet"]
    peer = [sys.executable, "-m", "benchmarks.peers.pyroomacoustics_plate", str(sensors)]
    ra, rb = _pair(cmd, [*peer, str(rir)], repeats, clean=(data, rir))
    return {
        "command": f"gwogm simulate {SCENARIO} -o DATA.h5 --workers 1 --quiet",
        "peer": "python -m benchmarks.peers.pyroomacoustics_plate SENSORS.npz OUT.h5",
        "ascans": 2 * rooms,
        **_summary(ra, "gwogm"),
        **_summary(rb, "peer"),
        "ratio": median_ratio([r.wall_s for r in ra], [r.wall_s for r in rb]),
        "cpu_ratio": median_ratio([r.cpu_s for r in ra], [r.cpu_s for r in rb]),
        "repeats": repeats,
    }


def _map(repeats: int) -> dict[str, Any]:
    import h5py

    from ._data import fea_dataset

    data = fea_dataset()
    with h5py.File(data, "r") as f:
        ascan_mb = f["ascan"].size * f["ascan"].dtype.itemsize / 2**20
    out: dict[str, Any] = {"dataset": f"{SCENARIO} seed 0", "ascan_mb": ascan_mb}
    peer = [sys.executable, "-m", "benchmarks.peers.h5py_read", str(data)]
    for model in ("wall", "cone"):
        result = scratch() / f"map-{model}.h5"
        cmd = [gwogm(), "map", str(data), "-o", str(result), "--model", model]
        ra, rb = _pair(cmd, peer, repeats, clean=(result,))
        out[model] = {
            "command": f"gwogm map DATA.h5 -o MAP.h5 --model {model}",
            "peer": "python -m benchmarks.peers.h5py_read DATA.h5",
            **_summary(ra, "gwogm"),
            **_summary(rb, "peer"),
            "ratio": median_ratio([r.wall_s for r in ra], [r.wall_s for r in rb]),
            "peak_over_ascan_bytes": max(r.peak_rss_mb for r in ra) / ascan_mb,
            "repeats": repeats,
        }
    return out


def _cold_start() -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="gwogm-cold-") as tmp:
        cache = Path(tmp) / "numba-cache"
        env_before = os.environ.get("NUMBA_CACHE_DIR")
        os.environ["NUMBA_CACHE_DIR"] = str(cache)
        try:
            warm = checked(run_child([sys.executable, "-m", "eval.warmup"]), "eval.warmup")
            first = checked(
                run_child([gwogm(), "run", COLD_SCENARIO, "-o", f"{tmp}/a", "--quiet"]),
                "gwogm run",
            )
            shutil.rmtree(cache)
            cold = checked(
                run_child([gwogm(), "run", COLD_SCENARIO, "-o", f"{tmp}/b", "--quiet"]),
                "gwogm run",
            )
        finally:
            if env_before is None:
                os.environ.pop("NUMBA_CACHE_DIR", None)
            else:
                os.environ["NUMBA_CACHE_DIR"] = env_before
    return {
        "command": f"gwogm run {COLD_SCENARIO} -o DIR --quiet",
        "warmup_s": warm.wall_s,
        "first_run_after_warmup_s": first.wall_s,
        "first_run_without_warmup_s": cold.wall_s,
    }


def run(*, quick: bool = False) -> dict[str, Any]:
    repeats = 1 if quick else REPEATS
    row: dict[str, Any] = {"simulate": _simulate(repeats), "map": _map(repeats)}
    row["cold_start"] = _cold_start()
    s, c = row["simulate"], row["cold_start"]
    wall, cone = row["map"]["wall"], row["map"]["cone"]
    print(
        f"  commands: simulate {s['gwogm_wall_s']:.2f} s vs pyroomacoustics "
        f"{s['peer_wall_s']:.2f} s (ratio {s['ratio']:.2f}); map wall "
        f"{wall['gwogm_wall_s']:.2f} s, cone {cone['gwogm_wall_s']:.2f} s vs h5py "
        f"{wall['peer_wall_s']:.2f} s; cold start: warm-up {c['warmup_s']:.1f} s, first run "
        f"{c['first_run_after_warmup_s']:.1f} s ({c['first_run_without_warmup_s']:.1f} s "
        "without)",
        flush=True,
    )
    return row
