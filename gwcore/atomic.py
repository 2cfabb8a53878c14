"""Write a file so that readers see either the old file or the whole new one.

:func:`atomic_path` hands out a temporary name in the destination's folder; when the
block ends without an exception the temporary file is given the permissions a plain
``open()`` would give (``0o666`` less the umask) and renamed over the destination, else
it is removed and the destination is left as it was.

:func:`uninterrupted` holds a Ctrl-C back while a commit of several steps runs (removing
a partial file's progress markers, closing it, renaming it; renaming a command's outputs
one after the other), so that an interrupt leaves either the state before the commit or
the whole committed result, never half of each.
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from collections.abc import Iterator
from typing import Any

__all__ = ["atomic_path", "umask", "umask_mode", "uninterrupted"]


def umask() -> int:
    """The process umask (read without changing it for longer than the call)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def umask_mode() -> int:
    """The mode a new file gets from ``open()``: ``0o666`` less the process umask."""
    return 0o666 & ~umask()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, suffix: str = "") -> Iterator[str]:
    """Yield a temporary path beside ``path``; rename it to ``path`` on success.

    Parameters
    ----------
    path : the destination
    suffix : ending of the temporary name (some writers choose a format by it)
    """
    dest = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(dest))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=suffix, dir=folder)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, umask_mode())
        os.replace(tmp, dest)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def uninterrupted() -> Iterator[None]:
    """Hold SIGINT back while the block runs; deliver it, once, when the block ends.

    Python runs signal handlers in the main thread between bytecodes, whichever thread
    the operating system gave the signal to, so the block swaps in a handler that only
    records the signal (masking it with ``pthread_sigmask`` would not do: another
    thread may take it). At the end the previous handler is put back and a held
    signal is raised again (:func:`signal.raise_signal`), for that handler to act on
    as if it had just arrived. Outside the main thread handlers cannot be changed; the
    block then runs as it is.
    """
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is None  # a handler not set from Python
    ):
        yield
        return
    held: list[int] = []

    def hold(signum: int, frame: Any) -> None:
        held.append(signum)

    previous = signal.signal(signal.SIGINT, hold)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if held:
            signal.raise_signal(signal.SIGINT)
