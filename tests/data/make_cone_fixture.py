"""Write the cone-model fixture of ``tests/ogm/test_cone_fixture.py`` (run by hand only).

The fixture pins the map of the paper's Algorithm 2 (``ogm.build_map`` as it stood at
commit e59f4ea, before issue 16) on a small stored dataset. It was made at e59f4ea by::

    git checkout e59f4ea   # or a worktree of it
    PYTHONPATH=$PWD .venv/bin/python tests/data/make_cone_fixture.py

which simulates ``tests/data/cone-fixture.toml`` (seed 0, one worker) to
``tests/data/cone-fixture-s0.h5`` and writes the map of that dataset, built with the
explicit extent :data:`EXTENT`, to ``tests/data/cone-fixture-map.npz``. Running it on a
later commit overwrites the fixture with that commit's map, which defeats the test: do it
only on a commit whose cone mapping is known to be the one of e59f4ea, and say so in the
commit message. ``--map-only`` keeps the stored dataset and rewrites the map alone.

The test never runs this: pytest imports the module (``--doctest-modules``) and finds
nothing to run.
"""

from __future__ import annotations

import argparse
import dataclasses
import subprocess
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
SCENARIO = HERE / "cone-fixture.toml"
DATASET = HERE / "cone-fixture-s0.h5"
MAP = HERE / "cone-fixture-map.npz"
#: m, (x0, y0, x1, y1): the plate (0.6 x 0.4 m) and 10 mm around it.
EXTENT = (-0.01, -0.01, 0.61, 0.41)
SEED = 0


def cone_kw() -> dict[str, Any]:
    """``{"model": "cone"}`` once ``MappingParams`` has a ``model`` field, else ``{}``."""
    from ogm import MappingParams

    names = {f.name for f in dataclasses.fields(MappingParams)}
    return {"model": "cone"} if "model" in names else {}


def simulate() -> None:
    """The stored dataset, from the scenario beside this file."""
    import scenarios
    from gwsim.simulate import simulate_dataset

    DATASET.unlink(missing_ok=True)
    simulate_dataset(scenarios.load(str(SCENARIO)), DATASET, seed=SEED, workers=1,
                     progress=False)  # fmt: skip


def write_map() -> None:
    """The expected map: log-odds, grid and echo table as compressed arrays."""
    import ogm

    ds = ogm.read_dataset(DATASET)
    m = ogm.build_map(ds, ogm.MappingParams.from_dataset(ds, extent=EXTENT, **cone_kw()))
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=HERE, capture_output=True,
                            text=True, check=False).stdout.strip()  # fmt: skip
    arrays: dict[str, Any] = {
        "log_odds": m.log_odds, "origin": np.asarray(m.grid.origin, np.float64),
        "resolution": np.float64(m.grid.resolution), "extent": np.asarray(EXTENT, np.float64),
        "commit": np.str_(commit),
    }  # fmt: skip
    arrays.update({f"echo_{k}": v for k, v in m.echoes.columns().items()})
    np.savez_compressed(MAP, **arrays)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map-only", action="store_true", help="keep the stored dataset")
    if not ap.parse_args().map_only:
        simulate()
    write_map()
    print(f"{DATASET.name}: {DATASET.stat().st_size} B, {MAP.name}: {MAP.stat().st_size} B")


if __name__ == "__main__":
    main()
