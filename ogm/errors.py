"""Typed errors of the mapping package."""

from __future__ import annotations

from gwcore.errors import DatasetFormatError, InputError, MapFormatError

__all__ = ["DatasetFormatError", "MapFormatError", "MappingInputError"]


class MappingInputError(InputError):
    """A mapping parameter is out of range; names the parameter."""
