"""Typed errors of the SLAM package."""

from __future__ import annotations

from gwcore.errors import InputError

__all__ = ["SlamInputError", "BackendUnavailableError"]


class SlamInputError(InputError):
    """A SLAM parameter is out of range or the data cannot be used; names what."""


class BackendUnavailableError(SlamInputError):
    """The estimation library of a back end is not installed (the ``[slam]`` extra)."""
