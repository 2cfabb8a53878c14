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
commands   commands                 whole commands against their peers, cold start
explore    explore                  one exploration step against batch simulation per pose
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


def _commands(quick: bool) -> Any:
    from . import commands

    return commands.run(quick=quick)


def _explore(quick: bool) -> Any:
    from . import explore_step

    return explore_step.run(quick=quick)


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
    "commands": ("commands", _commands),
    "explore": ("explore", _explore),
}

#: (key, field, comparison, target); a dotted field reaches into nested figures. The
#: whole-command targets of issue 18 first; ``cell_updates_per_s`` is a diagnostic, not
#: a target (the kernel is ~0.1 s of a map), and the simulator's per-order speed rows
#: give way to the whole-command ratio.
TARGETS: list[tuple[str, str, str, float]] = [
    ("commands", "simulate.ratio", "<=", 1.0),
    ("commands", "map.wall.ratio", "<=", 3.0),
    ("commands", "map.cone.ratio", "<=", 3.0),
    ("commands", "map.wall.peak_over_ascan_bytes", "<=", 2.0),
    ("commands", "map.cone.peak_over_ascan_bytes", "<=", 2.0),
    ("commands", "cold_start.first_run_after_warmup_s", "<=", 30.0),
    ("ogm", "naive_ratio", ">=", 100.0),
    ("ogm", "stream_ratio", "<=", 5.0),
    ("ogm", "whole_map_s", "<=", 2.0),
    ("end_to_end", "wall_s", "<=", 20.0),
    ("end_to_end", "simulate_wall_s", "<=", 10.0),
    ("memory", "peak_rss_mb", "<=", 1024.0),
    ("memory", "map_over_ascan_bytes", "<=", 2.0),
    ("dask", "speedup", ">=", 1.8),
    ("explore", "step_ms", "<=", 50.0),
]


def _ok(value: float, op: str, target: float) -> bool:
    return value >= target if op == ">=" else value <= target


def figure(results: dict[str, Any], key: str, field: str) -> Any:
    """``results[key]`` followed along the dotted ``field`` (None where absent)."""
    v: Any = results.get(key, {})
    for part in field.split("."):
        v = v.get(part) if isinstance(v, dict) else None
    return v


def table(results: dict[str, Any]) -> str:
    """The results as a plain-text table (what ``make bench`` prints)."""
    lines = []
    sim = results.get("sim_vs_pyroomacoustics")
    if sim:
        lines.append("sim_vs_pyroomacoustics (2 A-scans, c = 3200 m/s, fs = 10 MHz)")
        lines.append(
            f"  {'room':15s} {'order':>5s} {'gwsim ms':>10s} {'pra ms':>10s} {'ratio':>8s} "
            f"{'max_dt s':>10s} {'matched':>8s}"
        )
        for r in sim:
            lines.append(
                f"  {r['room']:15s} {r['order']:5d} {r['gwsim_s'] * 1e3:10.2f} "
                f"{r['pyroomacoustics_s'] * 1e3:10.2f} {r['ratio']:8.3f} "
                f"{r['max_dt_s']:10.2e} {r.get('paths_matched', 0):8d}"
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
        (
            "memory",
            [
                "poses",
                "peak_rss_mb",
                "poses_small",
                "peak_rss_mb_small",
                "map_peak_rss_mb",
                "map_peak_rss_mb_small",
                "map_over_ascan_bytes",
            ],
        ),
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
    if "commands" in results and "error" not in results["commands"]:
        lines.append("commands (whole processes, paired with their peers)")
        for k, f, op, t in TARGETS:
            v = figure(results, k, f) if k == "commands" else None
            if isinstance(v, int | float):
                lines.append(
                    f"  {f:38s} {v:10.4g}   (target {op} {t:g}: "
                    f"{'ok' if _ok(float(v), op, t) else 'MISS'})"
                )
    return "\n".join(lines)


def _commands_markdown(results: dict[str, Any]) -> list[str]:
    """The whole-command table (section ``commands``), or nothing."""
    c = results.get("commands")
    if not isinstance(c, dict) or "error" in c:
        return []

    def spread(each: list[float]) -> str:
        return f"{min(each):.2f}-{max(each):.2f}"

    out = [
        "| command | wall s (spread) | CPU s | peak RSS MB | peer | peer wall s (spread) "
        "| ratio | target |",
        "| --- | ---: | ---: | ---: | --- | ---: | ---: | --- |",
    ]
    rows = [(c["simulate"], "simulate.ratio")]
    rows += [(c["map"][m], f"map.{m}.ratio") for m in ("wall", "cone")]
    for r, field in rows:
        op, t = next((op, t) for k, f, op, t in TARGETS if k == "commands" and f == field)
        ok = "ok" if _ok(r["ratio"], op, t) else "**miss**"
        out.append(
            f"| `{r['command']}` | {r['gwogm_wall_s']:.2f} ({spread(r['gwogm_wall_s_each'])}) "
            f"| {r['gwogm_cpu_s']:.2f} | {r['gwogm_peak_rss_mb']:.0f} | `{r['peer']}` "
            f"| {r['peer_wall_s']:.2f} ({spread(r['peer_wall_s_each'])}) | {r['ratio']:.2f} "
            f"| {op} {t:g} {ok} |"
        )
    cs = c["cold_start"]
    out += [
        "",
        f"Map memory: {c['map']['ascan_mb']:.0f} MB of A-scans; peak resident set "
        f"{c['map']['wall']['peak_over_ascan_bytes']:.2f}x that (wall model), "
        f"{c['map']['cone']['peak_over_ascan_bytes']:.2f}x (cone); target 2x.",
        "",
        f"Cold start (`{cs['command']}` with an empty numba cache): the warm-up of `make "
        f"install` {cs['warmup_s']:.1f} s, then the first run {cs['first_run_after_warmup_s']:.1f} "
        f"s (target 30 s); without the warm-up the first run takes "
        f"{cs['first_run_without_warmup_s']:.1f} s.",
        "",
    ]
    return out


def markdown(results: dict[str, Any]) -> str:
    """Markdown tables of ``results`` (for docs/performance.md)."""
    out = _commands_markdown(results) + [
        "| room | order | gwsim ms | pyroomacoustics ms | ratio | max_dt s |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in results.get("sim_vs_pyroomacoustics", []):
        out.append(
            f"| {r['room']} | {r['order']} | {r['gwsim_s'] * 1e3:.2f} | "
            f"{r['pyroomacoustics_s'] * 1e3:.2f} | {r['ratio']:.3f} | {r['max_dt_s']:.1e} |"
        )
    out += ["", "| key | figure | value | target |", "| --- | --- | ---: | --- |"]
    for key, field, op, tgt in TARGETS:
        v = figure(results, key, field)
        if not isinstance(v, int | float):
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
