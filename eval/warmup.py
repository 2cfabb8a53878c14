"""Compile gwogm's numba kernels once, right after install (``make install`` runs it).

The simulator's and the mapper's compiled kernels (``numba.njit(cache=True)``) are
compiled on their first call and cached beside their sources; in a fresh clone that
first call took ~48 s of a 55 s first ``gwogm run paper-lab-plate-v1`` (7 s once
cached). This simulates three tiny versions of the built-in plates (a weld, holes and a
cut, a re-entrant corner: every kernel and its argument types) and maps each with both
models, so the user's first command starts compiled. It prints what it does and how long
it took; it writes nothing outside a temporary folder and the numba cache.

``python -m eval.warmup``
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

#: The tiny runs: built-in id and overrides (few poses, short records).
RUNS: tuple[tuple[str, dict[str, object]], ...] = (
    ("paper-lab-plate-v1", {"robot.step": 0.5, "acquisition.duration": 0.8e-3}),
    ("paper-fea-plate-v1", {"robot.step": 0.5, "acquisition.duration": 0.8e-3}),
    ("l-plate-v1", {"robot.step": 0.4, "acquisition.duration": 0.8e-3}),
)


def warm_up(out: Path) -> None:
    """Simulate and map every tiny run into ``out`` (both mapping models)."""
    import gwsim
    import ogm
    import scenarios

    for sid, overrides in RUNS:
        s = scenarios.load(sid, dict(overrides))
        path = gwsim.simulate_dataset(s, out / f"{sid}.h5", workers=1, progress=False)
        ds = ogm.read_dataset(path)
        for model in ("wall", "cone"):
            ogm.build_map(ds, ogm.MappingParams.from_dataset(ds, model=model))


def main() -> int:
    print("gwogm: compiling the numba kernels once (cached for every later run) ...", flush=True)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="gwogm-warmup-") as d:
        warm_up(Path(d))
    print(f"gwogm: kernels compiled in {time.perf_counter() - t0:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
