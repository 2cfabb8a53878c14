"""Typed errors of the evaluation package."""

from __future__ import annotations

from gwcore.errors import GwogmError, InputError

__all__ = ["EvalInputError", "DatasetMismatchError", "BaselineFormatError", "RegressionError"]


class EvalInputError(InputError):
    """Bad input to scoring, baselines or studies; names the file or option."""


class DatasetMismatchError(EvalInputError):
    """The dataset a map was made from is missing or has changed (sha256 differs)."""


class BaselineFormatError(EvalInputError):
    """A baseline file is not a ``gwogm.baseline`` or names an unknown metric."""


class RegressionError(GwogmError, AssertionError):
    """Raised by :func:`eval.testing.assert_no_regression`; lists each regressed metric."""
