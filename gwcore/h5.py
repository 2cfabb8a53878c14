"""Opening gwogm HDF5 files and reading their attributes, with one-line errors.

Every reader of a gwogm file goes through :func:`open_checked`: it refuses a missing
file, a folder, an unreadable file, a file that is not HDF5, and a file of another
format or version, each with one line that names the file and what is wrong.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from .errors import FormatError

__all__ = ["open_checked", "os_reason", "plain", "real_scalar", "text_attr"]


def plain(value: Any) -> Any:
    """HDF5 attribute value -> Python scalar, ``str`` or ndarray (strings decoded)."""
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "SO":
            return np.array([v.decode() if isinstance(v, bytes) else str(v) for v in value])
        return value
    if isinstance(value, np.generic):
        return value.item()
    return value


def os_reason(e: OSError) -> str:
    """The first clause of an h5py/HDF5 OSError, for a one-line message."""
    return str(e).split("(")[0].strip().rstrip(",") or type(e).__name__


def _describe(value: Any) -> str:
    if isinstance(value, str | bytes):
        return "a string"
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape}"
    return repr(value)


def real_scalar(
    attrs: Any,
    name: str,
    where: str,
    *,
    error: type[FormatError] = FormatError,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """Attribute ``name`` of ``attrs`` as a finite real number within the bounds.

    Parameters
    ----------
    attrs : h5py AttributeManager or mapping
    name : the attribute
    where : prefix of the error message (the file, or the file and the object)
    error : the FormatError subclass to raise
    low, high : bounds (inclusive unless ``low_open`` / ``high_open``)
    unit : unit named in the message

    Raises
    ------
    FormatError (the ``error`` class), naming the attribute, its value and the bound.
    """
    raw = attrs[name]
    value = raw.item() if isinstance(raw, np.ndarray) and raw.shape in ((), (1,)) else raw
    value = value.item() if isinstance(value, np.generic) else value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise error(f"{where}: attribute {name!r} must be a real number, got {_describe(value)}")
    v = float(value)
    u = f" {unit}" if unit else ""
    if not np.isfinite(v):
        raise error(f"{where}: attribute {name!r} is {v}; it must be finite")
    if low is not None and (v <= low if low_open else v < low):
        rel = ">" if low_open else ">="
        raise error(f"{where}: attribute {name!r} is {v:g}{u}; it must be {rel} {low:g}{u}")
    if high is not None and (v >= high if high_open else v > high):
        rel = "<" if high_open else "<="
        raise error(f"{where}: attribute {name!r} is {v:g}{u}; it must be {rel} {high:g}{u}")
    return v


def text_attr(attrs: Any, name: str, default: str = "") -> str:
    """Attribute ``name`` as text (``default`` when absent)."""
    if name not in attrs:
        return default
    v = plain(attrs[name])
    return v if isinstance(v, str) else str(v)


def open_checked(
    path: str | os.PathLike[str],
    fmt: str,
    version: int,
    *,
    what: str,
    error: type[FormatError] = FormatError,
) -> Any:
    """Open a gwogm HDF5 file for reading after checking what it is.

    Parameters
    ----------
    path : the file
    fmt : the expected root attribute ``format`` (e.g. ``"gwogm.dataset"``)
    version : the expected ``format_version`` (an integer; 1.5 or "1" are refused)
    what : the kind of file for messages ("dataset", "map")
    error : the FormatError subclass to raise

    Returns
    -------
    h5py.File, open read-only (use it as a context manager).

    Raises
    ------
    FileNotFoundError : the file does not exist
    FormatError (``error``) : a folder, an unreadable file, not HDF5, another format or
        version; one line naming the file.
    """
    import h5py

    p = os.fspath(path)
    if not os.path.exists(p):
        raise FileNotFoundError(2, "No such file", p)
    if os.path.isdir(p):
        raise error(f"{p}: is a folder, not a {what} file")
    if not os.access(p, os.R_OK):
        raise error(f"{p}: permission denied (the {what} file cannot be read)")
    try:
        f = h5py.File(p, "r")
    except OSError as e:
        raise error(f"{p}: not an HDF5 file ({os_reason(e)})") from None
    try:
        got = plain(f.attrs.get("format", None))
        if got != fmt:
            said = "no 'format' attribute" if got is None else f"format is {got!r}"
            raise error(f"{p}: not a gwogm {what} ({said}; expected {fmt!r})")
        if "format_version" not in f.attrs:
            raise error(f"{p}: missing root attribute 'format_version'")
        ver = plain(f.attrs["format_version"])
        if isinstance(ver, bool) or not isinstance(ver, int) or ver != version:
            raise error(
                f"{p}: format_version is {ver!r}; this reader reads version {version} (an integer)"
            )
    except BaseException:
        f.close()
        raise
    return f
