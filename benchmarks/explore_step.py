"""Time of one exploration step (sense + update + plan) on the FEA plate at 1 mm.

    .venv/bin/python -m benchmarks.explore_step [--budget N] [--planner P]

Runs ``gwogm explore paper-fea-plate-v1`` as a whole process into a temporary folder
and prints the medians of its ``explore.json`` (``ms_per_step``: sense, update, plan,
total) and the wall time. Not part of ``make test``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=int, default=40)
    ap.add_argument("--planner", default="frontier")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "run"
        cmd = [sys.executable, "-m", "gwogm", "explore", "paper-fea-plate-v1", "-o", str(out),
               "--budget", str(args.budget), "--planner", args.planner, "-q"]  # fmt: skip
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        summary = json.loads((out / "explore.json").read_text(encoding="utf-8"))
    ms = summary["ms_per_step"]
    print(json.dumps({"poses": summary["poses"], "wall_s": wall, "ms_per_step": ms}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
