"""Regenerate the committed CI baselines ``eval/baselines/<id>.json``.

``python -m eval.make_baselines [ID ...]`` runs ``gwogm run ID`` (seed 0, default
scenario) for each id (default: :data:`BASELINE_IDS`) into a temporary folder and writes
the baseline of its scores with the default tolerances. Re-run it, and commit the result
with a message saying why, when a deliberate change moves the numbers.
"""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

__all__ = ["BASELINE_IDS", "BASELINE_SEED", "baseline_path", "main"]

#: Scenarios with a committed baseline (the ones the test suite runs in full).
BASELINE_IDS = ("paper-lab-plate-v1", "paper-fea-plate-v1")
#: Seed of the baseline runs.
BASELINE_SEED = 0


def baseline_path(scenario_id: str) -> Path:
    """Where the committed baseline of ``scenario_id`` lives."""
    return Path(__file__).resolve().parent / "baselines" / f"{scenario_id}.json"


def main(argv: Sequence[str] | None = None) -> int:
    from .baseline import write_baseline
    from .run import run
    from .scores import headline

    ids = list(argv) if argv else list(BASELINE_IDS)
    for sid in ids:
        with tempfile.TemporaryDirectory(prefix=f"gwogm-baseline-{sid}-") as tmp:
            res = run(sid, tmp, seed=BASELINE_SEED, plots=False, report=False, progress=False)
            p = write_baseline(res.scores, baseline_path(sid))
        print(f"== {sid} -> {p}\n{headline(res.scores)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
