"""Typed errors of the simulator."""

from __future__ import annotations

from gwcore.errors import GwogmError, InputError

__all__ = ["SimulationInputError", "DatasetWriteError"]


class SimulationInputError(InputError):
    """Bad input to the simulator (a dataset to resume that does not match, bad options)."""


class DatasetWriteError(GwogmError, OSError):
    """The dataset could not be written (disk, permissions)."""
