"""Memory bounds of a command: the bound, and the one-line refusal above it.

Each stage estimates what its work holds at once (:func:`gwsim.budget.simulate_memory`,
:func:`ogm.budget.map_memory`); the command line compares the estimate with the bound
here before any work starts (``--max-memory``).
"""

from __future__ import annotations

import os

from .errors import ResourceError

__all__ = ["DEFAULT_BOUND", "default_bound", "check_memory", "format_bytes"]

#: Largest estimate accepted without ``--max-memory``, bytes (also at most half the
#: physical memory, :func:`default_bound`).
DEFAULT_BOUND = 8 * 2**30


def default_bound() -> int:
    """:data:`DEFAULT_BOUND`, or half the physical memory when that is less."""
    try:
        physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return DEFAULT_BOUND
    return min(DEFAULT_BOUND, physical // 2) if physical > 0 else DEFAULT_BOUND


def format_bytes(n: float) -> str:
    """``8.0 GiB``, ``512 MiB``, ``3.2 kiB``."""
    for unit, size in (("GiB", 2**30), ("MiB", 2**20), ("kiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} B"


def check_memory(need: int, bound: int | None, what: str) -> None:
    """Refuse ``need`` bytes above ``bound`` (None: :func:`default_bound`)."""
    limit = default_bound() if bound is None else bound
    if need > limit:
        raise ResourceError(
            f"{what} needs about {format_bytes(need)} of memory, more than the bound of "
            f"{format_bytes(limit)}; reduce the work or raise max_memory"
        )
