"""Full-wave A-scans of a whole scenario written as a dataset file (docs/dataset.md)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from scenarios import Scenario

from .solver import FullWaveSimulator

__all__ = ["simulate_fullwave_dataset"]


def simulate_fullwave_dataset(
    scenario: Scenario,
    path: str | os.PathLike[str],
    *,
    seed: int = 0,
    spacing: float = 1.0e-3,
    crop: tuple[float, float, float, float] | None = None,
    space_order: int = 4,
    noise: bool = True,
    progress: bool = False,
) -> Path:
    """Full-wave A-scans of every pose of ``scenario`` into a dataset file (docs/dataset.md).

    Same layout, attributes and truth tables as :func:`gwsim.simulate.simulate_dataset`
    (truth rows come from the ray tracer: the geometry is the same), A-scans from
    :class:`FullWaveSimulator` in reference units, then the scenario's electronics (noise,
    dead zone, digitiser) with the same per-pose seeds unless ``noise=False``.
    """
    from gwsim.dataset import DatasetWriter
    from gwsim.simulate import PoseSimulator

    out = Path(path)
    ray = PoseSimulator(scenario)
    fw = FullWaveSimulator(scenario, spacing=spacing, crop=crop, space_order=space_order)
    fw.calibrate()
    assert fw.reference is not None
    attrs = ray.file_attrs(seed)
    attrs["software"] = attrs["software"] + " fullwave (devito)"
    attrs["simulator"] = "fullwave"
    attrs["fullwave_spacing"] = float(spacing)
    writer = DatasetWriter.open(out, ray.dataset_content(seed, attrs=attrs, reference=fw.reference))
    try:
        for i in range(len(ray.poses)):
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))
            truth = ray.run_pose(i, seed)
            A, R = len(ray.arrangements), len(ray.receivers)
            asc = np.empty((A, R, len(ray.time)), dtype=np.float32)
            for a in range(A):
                res = fw.run(i, a)
                for r in range(R):
                    clean = res.ascan[r]
                    asc[a, r] = ray.electronics.apply(clean, ray.time, rng) if noise else clean
                if progress:
                    print(f"fullwave pose {i} arrangement {a}: {res.elapsed:.1f} s")
            writer.write_pose(i, asc, truth.arrivals)
    except BaseException:
        writer.close()
        raise
    return writer.finish()
