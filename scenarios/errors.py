"""Typed errors of the scenarios package.

Every error names the file, the key and the reason, so the command line can print
one line and exit 2 (docs/design.md, "Errors and exit codes").
"""

from __future__ import annotations

from gwcore.errors import InputError

__all__ = ["ScenarioError", "ScenarioWarning", "UnknownScenarioError"]


class ScenarioError(InputError):
    """A scenario file or override is invalid.

    Parameters
    ----------
    source : str
        The file (or built-in id) that was being read.
    key : str
        Dotted key that is wrong, e.g. ``"plate.outline"``; empty for whole-file errors.
    reason : str
        What is wrong and, where possible, what would be right.
    """

    def __init__(self, source: str, key: str, reason: str) -> None:
        self.source = source
        self.key = key
        self.reason = reason
        where = f"{source}: " if source else ""
        what = f"key '{key}': " if key else ""
        super().__init__(f"{where}{what}{reason}")


class UnknownScenarioError(ScenarioError):
    """An id that is neither a built-in scenario nor an existing file."""


class ScenarioWarning(UserWarning):
    """A scenario that is valid but probably not what the author meant."""
