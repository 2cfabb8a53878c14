"""Run the benchmarks, write ``benchmarks/results.json`` and print a table.

    .venv/bin/python -m benchmarks.run                # every section (make bench)
    .venv/bin/python -m benchmarks.run sim ogm        # some sections; others kept
    .venv/bin/python -m benchmarks.run --quick        # fewer repeats, smaller runs

Sections and their ``results.json`` keys (the contract of issue 6; more keys beside):

========== ======================== =====================================================
section    key                      what
========== ======================== =====================================================
sim        sim_vs_pyroomacoustics   gwsim paths + 2 A-scans vs pyroomacoustics ISM + RIRs
ogm        ogm                      cone kernel vs literal Algorithm 1 and a memory stream
end_to_end end_to_end               ``gwogm run paper-fea-plate-v1`` wall time and memory
memory     memory                   ``gwogm simulate`` of 10 000 poses: peak RSS
dask       dask                     a study grid on 2 vs 1 dask workers
========== ======================== =====================================================

Not part of ``make test``: nothing here is collected by pytest.
"""

from __future__ import annotations

import argparse
import json
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ._util import machine

__all__ = ["SECTIONS", "main", "markdown", "table"]

RESULTS = Path(__file__).resolve().parent / "results.json"


def _sim(quick: bool) -> Any:
    from . import sim_vs_pyroomacoustics

    return sim_vs_pyroomacoustics.run(quick=quick)


def _ogm(quick: bool) -> Any:
    from . import ogm_map

    return ogm_map.run(quick=quick)


def _end_to_end(quick: bool) -> Any:
    from . import end_to_end

    return end_to_end.run(quick=quick)


def _memory(quick: bool) -> Any:
    from . import memory

    return memory.run(quick=quick)


def _dask(quick: bool) -> Any:
    from . import dask_speedup

    return dask_speedup.run(quick=quick)


#: section name -> (results key, runner)
SECTIONS: dict[str, tuple[str, Callable[[bool], Any]]] = {
    "sim": ("sim_vs_pyroomacoustics", _sim),
    "ogm": ("ogm", _ogm),
    "end_to_end": ("end_to_end", _end_to_end),
    "memory": ("memory", _memory),
    "dask": ("dask", _dask),
}

#: (key, field, comparison, target) of issue 6; ``None`` field = per row of the list.
TARGETS: list[tuple[str, str, str, float]] = [
    ("ogm", "naive_ratio", ">=", 100.0),
    ("ogm", "stream_ratio", "<=", 5.0),
    ("ogm", "cell_updates_per_s", ">=", 1e9),
    ("ogm", "whole_map_s", "<=", 2.0),
    ("end_to_end", "wall_s", "<=", 20.0),
    ("end_to_end", "simulate_wall_s", "<=", 10.0),
    ("memory", "peak_rss_mb", "<=", 1024.0),
    ("dask", "speedup", ">=", 1.8),
]


def _ok(value: float, op: str, target: float) -> bool:
    return value >= target if op == ">=" else value <= target


def _sim_target(row: dict[str, Any]) -> float | None:
    if row["order"] <= 5:
        return 1.0
    if row["order"] == 8 and row["room"] == "rectangle-hole":
        return 0.1
    return None


def table(results: dict[str, Any]) -> str:
    """The results as a plain-text table (what ``make bench`` prints)."""
    lines = []
    sim = results.get("sim_vs_pyroomacoustics")
    if sim:
        lines.append("sim_vs_pyroomacoustics (2 A-scans, c = 3200 m/s, fs = 10 MHz)")
        lines.append(
            f"  {'room':15s} {'order':>5s} {'gwsim ms':>10s} {'pra ms':>10s} {'ratio':>8s} "
            f"{'target':>7s} {'max_dt s':>10s} {'matched':>8s}"
        )
        for r in sim:
            t = _sim_target(r)
            mark = "" if t is None else ("ok" if r["ratio"] <= t else "MISS")
            lines.append(
                f"  {r['room']:15s} {r['order']:5d} {r['gwsim_s'] * 1e3:10.2f} "
                f"{r['pyroomacoustics_s'] * 1e3:10.2f} {r['ratio']:8.3f} "
                f"{'' if t is None else f'<={t:g}':>7s} {r['max_dt_s']:10.2e} "
                f"{r.get('paths_matched', 0):8d} {mark}"
            )
    for key, fields in (
        (
            "ogm",
            [
                "cell_updates",
                "seconds",
                "cell_updates_per_s",
                "naive_ratio",
                "stream_ratio",
                "echo_s",
                "whole_map_s",
            ],
        ),
        ("end_to_end", ["scenario", "wall_s", "cpu_s", "peak_rss_mb", "simulate_wall_s"]),
        ("memory", ["poses", "peak_rss_mb", "poses_small", "peak_rss_mb_small"]),
        ("dask", ["workers", "speedup", "one_worker_s", "two_workers_s"]),
    ):
        if key not in results:
            continue
        if "error" in results[key]:
            lines.append(f"{key}\n  error: {results[key]['error'][:200]}")
            continue
        lines.append(key)
        for f in fields:
            v = results[key].get(f)
            txt = f"{v:.4g}" if isinstance(v, float) else str(v)
            tgt = [(op, t) for k, ff, op, t in TARGETS if k == key and ff == f]
            if tgt and isinstance(v, int | float):
                op, t = tgt[0]
                txt += f"   (target {op} {t:g}: {'ok' if _ok(float(v), op, t) else 'MISS'})"
            lines.append(f"  {f:22s} {txt}")
    return "\n".join(lines)


def markdown(results: dict[str, Any]) -> str:
    """Markdown tables of ``results`` (for docs/performance.md)."""
    out = [
        "| room | order | gwsim ms | pyroomacoustics ms | ratio | target | max_dt s |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in results.get("sim_vs_pyroomacoustics", []):
        t = _sim_target(r)
        tt = "" if t is None else f"<= {t:g} {'ok' if r['ratio'] <= t else '**miss**'}"
        out.append(
            f"| {r['room']} | {r['order']} | {r['gwsim_s'] * 1e3:.2f} | "
            f"{r['pyroomacoustics_s'] * 1e3:.2f} | {r['ratio']:.3f} | {tt} | "
            f"{r['max_dt_s']:.1e} |"
        )
    out += ["", "| key | figure | value | target |", "| --- | --- | ---: | --- |"]
    for key, field, op, tgt in TARGETS:
        v = results.get(key, {}).get(field)
        if v is None:
            continue
        ok = "ok" if _ok(float(v), op, tgt) else "**miss**"
        out.append(f"| {key} | {field} | {v:.4g} | {op} {tgt:g} {ok} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.run", description="gwogm benchmarks")
    ap.add_argument(
        "sections",
        nargs="*",
        metavar="SECTION",
        help=f"any of {', '.join(SECTIONS)} (default: all)",
    )
    ap.add_argument("--quick", action="store_true", help="fewer repeats (smoke run)")
    ap.add_argument("-o", "--output", type=Path, default=RESULTS, help="results file")
    ap.add_argument(
        "--markdown", action="store_true", help="print the results file as Markdown; run nothing"
    )
    args = ap.parse_args(argv)
    if args.markdown:
        print(markdown(json.loads(args.output.read_text())))
        return 0
    bad = [n for n in args.sections if n not in SECTIONS]
    if bad:
        ap.error(f"unknown section(s) {', '.join(bad)}; choose from {', '.join(SECTIONS)}")
    names = args.sections or list(SECTIONS)
    results: dict[str, Any] = {}
    if args.output.exists():  # keep the sections not run this time
        results = json.loads(args.output.read_text())
    results["machine"] = machine()
    t0 = time.perf_counter()
    failed: list[str] = []
    for name in names:
        key, fn = SECTIONS[name]
        print(f"[{name}]", flush=True)
        t = time.perf_counter()
        try:
            results[key] = fn(args.quick)
        except Exception as e:  # record it, keep the other sections' figures
            traceback.print_exc()
            failed.append(name)
            results[key] = {"error": f"{type(e).__name__}: {e}"[:2000]}
        results.setdefault("section_seconds", {})[name] = round(time.perf_counter() - t, 1)
        args.output.write_text(json.dumps(results, indent=2) + "\n")
    results["quick"] = bool(args.quick)
    args.output.write_text(json.dumps(results, indent=2) + "\n")
    print()
    print(table(results))
    print(f"\nwrote {args.output} in {time.perf_counter() - t0:.0f} s")
    if failed:
        print(f"failed sections: {', '.join(failed)} (see 'error' in the results)")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
