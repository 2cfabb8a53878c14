"""Output safety: check every output before the work, stage it, commit all or nothing.

A command that writes files declares them on one :class:`OutputSet`, together with the
files it reads, before it does any work::

    with OutputSet(inputs=[dataset]) as out:
        tmp_map = out.file(args.output, "-o")        # checked now (also against the other
        tmp_png = out.file(args.png, "--png")        # outputs), written later
        ... work ...
        write_map(m, tmp_map); write_png(m, tmp_png)
    # leaving the block without an error renames every staged file into place

Checks, each an :class:`~gwcore.errors.OutputError` (one line, exit 2 at the command
line) raised before anything is written:

- the output's folder exists, is a folder, and can be written into;
- a file output is not a folder, a folder output is not a file, an existing file output
  is writable (as ``open(path, "w")`` would need);
- the output does not resolve to one of the inputs: not the same path after
  :func:`os.path.realpath` (another spelling, a symbolic link), and not the same file
  (``st_dev``/``st_ino``: a hard link);
- no two outputs of the command resolve to the same file.

Staging: every output is written inside a private folder ``.gwogm-XXXXXX`` created in its
target's folder (same file system, so the final :func:`os.replace` is a rename), under its
target's own name, so a library that derives names from the path it is given (a ROS map
YAML naming its PGM, matplotlib choosing the format from the extension) sees the real
name. Only when the whole block succeeded is every staged output renamed into place;
any failure, or an interrupt, removes the staging folders and nothing else: what was at
the targets before is untouched. A committed file gets the permissions ``open()`` would
give it: those of the file it replaces, else ``0o666 & ~umask`` (``tempfile`` creates
``0600``); a committed new folder ``0o777 & ~umask``.

Why staging paths rather than an ``outputs`` argument to every library writer: the
library writers (``ogm.write_map``, ``eval.scores.write_json``, the plot savers) already
write one file atomically, and each keeps a one-path signature a Python caller can use
alone; what only the command knows is the set of files that must appear together and the
set of inputs they must not overwrite, so that is what this module owns.

Outputs that cannot be staged are declared with :meth:`OutputSet.reserve` (checked, not
staged): the dataset of ``simulate``, which the simulator writes as a resumable
``PATH.part`` and renames itself, and the folders of ``run``, ``study`` and ``validate``,
whose libraries write their files (and record their paths) while they run.
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from .atomic import umask, uninterrupted
from .errors import OutputError

__all__ = ["OutputSet", "check_output", "same_file"]

_STAGE_PREFIX = ".gwogm-"
PathLike = str | os.PathLike[str]


def same_file(a: PathLike, b: PathLike) -> bool:
    """True when ``a`` and ``b`` name the same file: the same path once links and
    spellings are resolved, or the same ``st_dev``/``st_ino`` (a hard link)."""
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        sa, sb = os.stat(a), os.stat(b)
    except OSError:
        return False
    return (sa.st_dev, sa.st_ino) == (sb.st_dev, sb.st_ino)


def _label(path: Path, label: str) -> str:
    return f"{label} {path}" if label else str(path)


def _check_folder_of(path: Path, label: str) -> None:
    parent = path.parent
    where = _label(path, label)
    if not parent.exists():
        raise OutputError(f"{where}: output folder {parent} does not exist")
    if not parent.is_dir():
        raise OutputError(f"{where}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{where}: cannot write into folder {parent} (permission denied)")


def check_output(
    path: PathLike, label: str = "", *, inputs: Iterable[PathLike] = (), folder: bool = False
) -> Path:
    """Check one output location (see the module docstring); returns it as a Path.

    Parameters
    ----------
    path : the file (or, with ``folder``, the folder) to be written
    label : how the caller named it (a flag such as ``-o``), for the message
    inputs : files the command reads; the output must not be any of them
    folder : the output is a folder of files rather than one file
    """
    p = Path(path)
    where = _label(p, label)
    if str(path) == "":
        raise OutputError(f"{label or 'output'}: empty path")
    _check_folder_of(p, label)
    if folder:
        if p.exists() and not p.is_dir():
            raise OutputError(f"{where}: is a file; give a folder")
        if p.is_dir() and not os.access(p, os.W_OK | os.X_OK):
            raise OutputError(f"{where}: cannot write into this folder (permission denied)")
    elif p.is_dir():
        raise OutputError(f"{where}: is a folder; give a file name")
    elif p.exists() and not os.access(p, os.W_OK):
        raise OutputError(f"{where}: permission denied (the file is read-only)")
    for i in inputs:
        if same_file(p, i):
            raise OutputError(f"{where}: is the input {i}; writing it would destroy it")
    return p


@dataclass
class _Staged:
    target: Path
    staged: Path
    folder: bool


class OutputSet:
    """The outputs of one command: checked when declared, staged, committed together.

    Use as a context manager; leaving it normally commits (:meth:`commit`), leaving it
    with an exception (an interrupt too) discards (:meth:`discard`).
    """

    def __init__(self, inputs: Iterable[PathLike] = ()) -> None:
        self.inputs = [Path(i) for i in inputs]
        self._declared: list[tuple[Path, str]] = []
        self._staged: list[_Staged] = []
        self._stages: dict[Path, Path] = {}

    # ---- declaring -------------------------------------------------------------------
    def _declare(self, path: PathLike, label: str, folder: bool) -> Path:
        p = check_output(path, label, inputs=self.inputs, folder=folder)
        for other, other_label in self._declared:
            if same_file(p, other) or os.path.abspath(p) == os.path.abspath(other):
                raise OutputError(
                    f"{_label(p, label)}: is also the output {_label(other, other_label)}"
                )
        self._declared.append((p, label))
        return p

    def reserve(self, path: PathLike, label: str = "", *, folder: bool = False) -> Path:
        """Check an output the library writes in place itself; returns its path."""
        return self._declare(path, label, folder)

    def file(self, path: PathLike, label: str = "") -> Path:
        """Check a file output; returns the staged path to write it to."""
        return self._stage(self._declare(path, label, False), folder=False)

    def folder(self, path: PathLike, label: str = "") -> Path:
        """Check a folder output; returns a staged empty folder to write its files into."""
        staged = self._stage(self._declare(path, label, True), folder=True)
        staged.mkdir()
        return staged

    def _stage(self, target: Path, *, folder: bool) -> Path:
        parent = target.parent.resolve()
        stage = self._stages.get(parent)
        if stage is None:
            try:
                stage = Path(tempfile.mkdtemp(prefix=_STAGE_PREFIX, dir=parent))
            except OSError as e:
                raise OutputError(f"{target}: cannot write into {parent} ({e.strerror})") from None
            self._stages[parent] = stage
        staged = stage / target.name
        self._staged.append(_Staged(target, staged, folder))
        return staged

    # ---- finishing -------------------------------------------------------------------
    def commit(self) -> None:
        """Rename every staged output into place (call only when every one was written).

        A Ctrl-C meanwhile is held back until every output is in place: the outputs
        appear all together or not at all."""
        mask = umask()
        for s in self._staged:
            if not s.staged.exists():
                raise OutputError(f"{s.target}: the command wrote nothing there")
        with uninterrupted():
            for s in self._staged:
                if s.folder:
                    self._commit_folder(s, mask)
                else:
                    _set_mode(s.staged, s.target, 0o666 & ~mask)
                    os.replace(s.staged, s.target)
            self.discard()

    @staticmethod
    def _commit_folder(s: _Staged, mask: int) -> None:
        if not s.target.exists():
            os.chmod(s.staged, 0o777 & ~mask)
            for f in s.staged.rglob("*"):
                if f.is_file():
                    _set_mode(f, f, 0o666 & ~mask, keep=False)
            os.replace(s.staged, s.target)
            return
        for f in sorted(s.staged.rglob("*")):
            dest = s.target / f.relative_to(s.staged)
            if f.is_dir():
                dest.mkdir(exist_ok=True)
            else:
                _set_mode(f, dest, 0o666 & ~mask)
                os.replace(f, dest)

    def discard(self) -> None:
        """Remove the staging folders (and only them)."""
        for stage in self._stages.values():
            shutil.rmtree(stage, ignore_errors=True)
        self._stages.clear()
        self._staged.clear()

    def __enter__(self) -> OutputSet:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            try:
                self.commit()
            except BaseException:
                self.discard()
                raise
        else:
            self.discard()


def _set_mode(staged: Path, target: Path, default: int, *, keep: bool = True) -> None:
    """Give ``staged`` the mode of the file it replaces, else ``default``."""
    mode = default
    if keep:
        try:
            mode = stat.S_IMODE(os.stat(target).st_mode)
        except OSError:
            pass
    os.chmod(staged, mode)
