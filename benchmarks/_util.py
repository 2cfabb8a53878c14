"""Timing and process-measurement helpers shared by the benchmark sections.

Machines running these benchmarks are shared and noisy, so every comparison is timed
*paired*: the two programs alternate (A B, B A, A B ...) within one loop, and the
reported figures are medians of the repeats and the median of the per-repeat ratios.
"""

from __future__ import annotations

import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

__all__ = [
    "ChildRun",
    "alternate",
    "machine",
    "paired",
    "run_child",
    "timed",
]

ROOT = Path(__file__).resolve().parent.parent

A = TypeVar("A")
B = TypeVar("B")


def timed(fn: Callable[[], Any]) -> float:
    """Wall time of one call, s."""
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def alternate(
    a: Callable[[], A], b: Callable[[], B], *, repeats: int, warmup: int = 1
) -> tuple[list[A], list[B]]:
    """What ``a`` and ``b`` return over ``repeats`` calls each, alternating which runs
    first (A B, B A, ...), after ``warmup`` calls of each whose results are dropped."""
    for _ in range(warmup):
        a()
        b()
    ra: list[A] = []
    rb: list[B] = []
    for i in range(repeats):
        if i % 2 == 0:
            ra.append(a())
            rb.append(b())
        else:
            rb.append(b())
            ra.append(a())
    return ra, rb


def paired(
    a: Callable[[], Any], b: Callable[[], Any], *, repeats: int, warmup: int = 1
) -> tuple[list[float], list[float]]:
    """Times of ``a`` and ``b`` (s), alternating which runs first, after ``warmup`` calls."""
    return alternate(lambda: timed(a), lambda: timed(b), repeats=repeats, warmup=warmup)


def median_ratio(ta: Sequence[float], tb: Sequence[float]) -> float:
    """Median over repeats of ``ta[i] / tb[i]``."""
    return statistics.median(x / y for x, y in zip(ta, tb, strict=True))


def machine() -> dict[str, Any]:
    """The machine and the versions that the figures depend on."""
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions: dict[str, str] = {}
    for mod in ("numpy", "numba", "scipy", "h5py", "pyroomacoustics", "dask", "distributed"):
        try:
            versions[mod] = __import__(mod).__version__
        except ImportError:
            versions[mod] = "not installed"
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return {
        "nproc": os.cpu_count(),
        "cpu": cpu,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "load_average_1min_at_start": round(load, 2),
        **versions,
    }


@dataclass(frozen=True)
class ChildRun:
    """What one measured subprocess (and its whole process tree) used."""

    wall_s: float
    cpu_s: float  # user + system of the tree (every reaped descendant)
    peak_rss_mb: float  # largest resident set of any one process in the tree
    peak_tree_rss_mb: float  # largest sum of resident sets of the live tree (polled)
    returncode: int
    stderr: str


_WRAPPER = """
import json, resource, subprocess, sys, time
t = time.perf_counter()
p = subprocess.run(sys.argv[2:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
wall = time.perf_counter() - t
u = resource.getrusage(resource.RUSAGE_CHILDREN)
with open(sys.argv[1], "w") as f:
    json.dump({"wall": wall, "cpu": u.ru_utime + u.ru_stime, "maxrss_kb": u.ru_maxrss,
               "rc": p.returncode, "stderr": p.stderr[-4000:]}, f)
"""


def _children_map() -> dict[int, list[int]]:
    kids: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        kids.setdefault(ppid, []).append(int(d))
    return kids


def _tree_rss_kb(root: int) -> int:
    kids = _children_map()
    todo, total = [root], 0
    while todo:
        pid = todo.pop()
        todo.extend(kids.get(pid, []))
        try:
            with open(f"/proc/{pid}/statm") as f:
                total += int(f.read().split()[1]) * (resource.getpagesize() // 1024)
        except OSError:
            pass
    return total


def run_child(cmd: Sequence[str], *, cwd: str | os.PathLike[str] | None = None) -> ChildRun:
    """Run ``cmd`` in a fresh wrapper process and measure its whole process tree.

    ``resource.getrusage(RUSAGE_CHILDREN)`` in the wrapper gives the CPU time of every
    descendant and the largest ``ru_maxrss`` of any one of them (exact high-water marks,
    kernel-kept); polling ``/proc`` every 20 ms gives the peak of the tree's summed
    resident sets (shared pages counted once per process, so an upper bound).
    """
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "usage.json"
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(
            os.pathsep
        )
        p = subprocess.Popen(
            [sys.executable, "-c", _WRAPPER, str(out), *cmd], cwd=cwd or ROOT, env=env
        )
        peak = 0
        while p.poll() is None:
            peak = max(peak, _tree_rss_kb(p.pid))
            time.sleep(0.02)
        u = json.loads(out.read_text())
    return ChildRun(
        wall_s=float(u["wall"]),
        cpu_s=float(u["cpu"]),
        peak_rss_mb=u["maxrss_kb"] / 1024.0,
        peak_tree_rss_mb=peak / 1024.0,
        returncode=int(u["rc"]),
        stderr=str(u["stderr"]),
    )


def checked(r: ChildRun, what: str) -> ChildRun:
    """``r``, or RuntimeError naming ``what`` and the tail of its stderr if it failed."""
    if r.returncode != 0:
        raise RuntimeError(f"{what} failed ({r.returncode}): {r.stderr[-500:]}")
    return r


def gwogm() -> str:
    """The ``gwogm`` console script of the running interpreter's environment."""
    exe = Path(sys.executable).with_name("gwogm")
    return str(exe) if exe.exists() else "gwogm"


def has_command(*words: str) -> bool:
    """True if ``gwogm WORDS --help`` exits 0 (the subcommand exists)."""
    r = subprocess.run(
        [gwogm(), *words, "--help"], capture_output=True, text=True, cwd=ROOT, check=False
    )
    return r.returncode == 0
