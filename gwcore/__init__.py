"""gwcore: the floor every gwogm stage stands on.

It owns what the stages share and nothing else: the dataset and map file formats
(schemas, reader and writer helpers, one validator per format), the HDF5 open-and-check,
file hashing, safe output files, coordinate frames and the error root. It holds no physics
and imports only NumPy and h5py, so ``ogm`` can import it without seeing the simulator
(docs/design.md, "The floor").
"""

from __future__ import annotations

from .errors import GwogmError, InputError

__all__ = ["GwogmError", "InputError"]
