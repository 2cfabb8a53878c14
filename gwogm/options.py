"""Argument types and input checks shared by the commands.

Every numeric option is checked when the command line is parsed: each ``type=`` function
here raises :class:`argparse.ArgumentTypeError` with a one-line reason, which argparse
prints as ``gwogm: error: argument --flag: reason`` (exit 2) before any work starts.
Input files are checked here too (exists, is a file, readable), so that a folder or an
unreadable file is reported as such and not as "not an HDF5 file".
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path

from gwcore.errors import InputError

__all__ = [
    "add_executor_options",
    "MAX_SEED",
    "MAX_WORKERS",
    "MAX_SWEEP_FREQUENCIES",
    "seed",
    "workers",
    "positive_float",
    "finite_float",
    "float_in",
    "bounded_int",
    "memory_size",
    "input_file",
    "image_output",
    "clamp_workers",
]

#: Largest seed: numpy's SeedSequence takes any non-negative integer, the files store it
#: as int64.
MAX_SEED = 2**63 - 1
#: Most worker processes a command forks (a 2-core laptop to a large node).
MAX_WORKERS = 256
#: Most excitation frequencies of one ``sweep`` (each is a full simulation of one pose).
MAX_SWEEP_FREQUENCIES = 1000


def _integer(text: str) -> int:
    try:
        return int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def bounded_int(lo: int, hi: int) -> Callable[[str], int]:
    """An integer in [lo, hi]."""

    def parse(text: str) -> int:
        v = _integer(text)
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"must be in {lo}..{hi}, got {v}")
        return v

    return parse


seed = bounded_int(0, MAX_SEED)
workers = bounded_int(1, MAX_WORKERS)


def positive_float(text: str) -> float:
    """A finite number > 0."""
    v = _float(text)
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return v


def float_in(lo: float, hi: float) -> Callable[[str], float]:
    """A finite number in (lo, hi]."""

    def parse(text: str) -> float:
        v = _float(text)
        if not (math.isfinite(v) and lo < v <= hi):
            raise argparse.ArgumentTypeError(f"must be in ({lo:g}, {hi:g}], got {text}")
        return v

    return parse


def finite_float(text: str) -> float:
    """A finite number."""
    v = _float(text)
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return v


def extent(text: str) -> tuple[float, float, float, float]:
    """``X0,Y0,X1,Y1`` in m, finite, with X1 > X0 and Y1 > Y0."""
    parts = text.split(",")
    if len(parts) != 4:
        raise argparse.ArgumentTypeError(f"need X0,Y0,X1,Y1 (four numbers, m), got {text}")
    x0, y0, x1, y1 = (_float(v) for v in parts)
    if not all(math.isfinite(v) for v in (x0, y0, x1, y1)) or not (x1 > x0 and y1 > y0):
        raise argparse.ArgumentTypeError(
            f"need finite X0,Y0,X1,Y1 with X1 > X0, Y1 > Y0, got {text}"
        )
    return x0, y0, x1, y1


_UNITS = {"": 1, "k": 2**10, "m": 2**20, "g": 2**30, "t": 2**40}


def memory_size(text: str) -> int:
    """Bytes from ``8G``, ``512M``, ``2.5GiB`` or a plain number of bytes."""
    t = text.strip().lower().removesuffix("ib").removesuffix("b")
    unit = t[-1:] if t[-1:] in _UNITS and t[-1:] else ""
    number = t[: len(t) - len(unit)]
    try:
        v = float(number) * _UNITS[unit]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a memory size (e.g. 8G, 512M, 2.5GiB)"
        ) from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a positive size, got {text}")
    return int(v)


def input_file(path: str | os.PathLike[str], label: str = "", what: str = "") -> Path:
    """Check that an input file exists, is a file and can be read; returns it.

    ``label`` is the flag that named it, ``what`` the kind of file ("map"), for the
    message."""
    p = Path(path)
    where = f"{label} {p}" if label else str(p)
    if not p.exists():
        raise InputError(f"{where}: no such {what + ' ' if what else ''}file")
    if p.is_dir():
        raise InputError(f"{where}: is a folder; give a file")
    if not os.access(p, os.R_OK):
        raise InputError(f"{where}: permission denied")
    return p


def image_output(text: str) -> str:
    """A file name whose extension matplotlib can write (checked at parse time)."""
    from eval.plots import image_formats

    ext = Path(text).suffix.lower().lstrip(".")
    known = image_formats()
    if not ext:
        raise argparse.ArgumentTypeError(f"{text}: no image extension; give e.g. .png")
    if ext not in known:
        raise argparse.ArgumentTypeError(
            f"{text}: matplotlib cannot write .{ext} images; use one of {', '.join(sorted(known))}"
        )
    return text


def add_executor_options(p: argparse.ArgumentParser) -> None:
    """``--executor`` and ``--scheduler``, as simulate and study take them."""
    p.add_argument(
        "--executor",
        choices=("process", "dask"),
        default="process",
        help="local process pool (default) or dask.distributed (extra [dask])",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="dask scheduler address; without one a LocalCluster starts",
    )


def clamp_workers(requested: int | None, tasks: int, what: str = "--workers") -> int | None:
    """``requested`` at most ``tasks`` (one process per task is all that can be used),
    with a warning when it was more."""
    import warnings

    if requested is None or requested <= max(1, tasks):
        return requested
    n = max(1, tasks)
    warnings.warn(f"{what} {requested}: only {tasks} task(s) to run; using {n}", stacklevel=2)
    return n


def _model(text: str) -> str:
    """A name of ``ogm.params.MODELS``; ogm is imported when the option is parsed, not when
    the parser is built (a command that does not map need not import the mapper)."""
    from ogm.params import MODELS

    if text not in MODELS:
        raise argparse.ArgumentTypeError(f"must be one of {', '.join(MODELS)}, got {text!r}")
    return text


def add_model_option(p: argparse.ArgumentParser) -> None:
    """``--model wall|cone``: the mapper's inverse sensor model (docs/mapping.md)."""
    p.add_argument(
        "--model",
        type=_model,
        metavar="{wall,cone}",
        default=None,
        help="inverse sensor model: wall (default; specular walls from tangent lines) or "
        "cone (the paper's Algorithm 2, for comparison); docs/mapping.md",
    )
