"""gwsim: a 2D ray / image-source simulator of SH guided waves in plates (docs/physics.md).

It replaces the paper's FEA: tone-burst A-scans of PPM EMATs on plates with holes,
angled cuts and welds, along robot paths, written as dataset files (docs/dataset.md).

>>> import scenarios, gwsim                                   # doctest: +SKIP
>>> gwsim.simulate_dataset(scenarios.load("paper-fea-plate-v1"), "d.h5")   # doctest: +SKIP

The physics modules (``gwsim.modes``, ``gwsim.transducer`` ...) import without the
path tracer; the driver is loaded on first use.
"""

from __future__ import annotations

from typing import Any

__all__ = ["PoseSimulator", "simulate_dataset"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from . import simulate

        return getattr(simulate, name)
    raise AttributeError(f"module 'gwsim' has no attribute {name!r}")
