"""Reading and writing ``gwogm.dataset`` files, both built from :mod:`gwcore.dataset_schema`.

The reader returns plain NumPy arrays and a lazy A-scan accessor, so that a file with
10 000 poses is never loaded at once; it validates the whole header when it opens the
file and each block of A-scans as it reads it, and it reads ``truth`` only when asked
(:attr:`Dataset.truth`): a mapper never needs it. It knows nothing about the simulator:
any file that follows the format, measured or simulated, reads the same way.

The writer streams a dataset pose by pose into ``PATH.part`` and renames it to ``PATH``
only when it is complete; an interrupted run is resumed from its progress counter
(:meth:`DatasetWriter.open`). The file is readable by plain h5py and by
``xarray.open_dataset(path, engine="h5netcdf")``: dimension scales carry netCDF-4
dimension ids, and the 2-D ``pose`` variable is declared as the coordinate variable of
dimension ``pose`` through ``_Netcdf4Coordinates`` (as netCDF-4 does for 2-D coordinate
variables), so both ``f["pose"].shape == (P, 3)`` and ``ds.ascan.dims[0] == "pose"`` hold.

Examples
--------
>>> ds = read_dataset("data.h5")                      # doctest: +SKIP
>>> ds.ascan.shape                                    # doctest: +SKIP
(152, 3, 2, 20000)
>>> for p, block in ds.ascan.iter_poses():            # block: (A, R, T) float32
...     pass                                          # doctest: +SKIP
"""

from __future__ import annotations

import functools
import os
import zlib
from collections.abc import Generator, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .atomic import uninterrupted
from .dataset_schema import (
    ARRIVAL_COLUMNS,
    FORMAT,
    FORMAT_VERSION,
    PROGRESS_ATTR,
    ROWS_ATTR,
    check_ascan_block,
    check_pose_ascans,
    validate_header,
)
from .errors import DatasetFormatError, OutputError
from .h5 import open_checked, os_reason

__all__ = [
    "AScans",
    "Dataset",
    "DatasetContent",
    "DatasetWriter",
    "GZIP_LEVEL",
    "Truth",
    "encode_chunk",
    "part_path",
    "read_dataset",
    "read_truth",
    "scenario_section",
]

_PHONY = "This is a netCDF dimension but not a netCDF variable."


def _h5_dtype(dt: Any) -> Any:
    """A schema dtype as h5py takes it ("str": variable-length UTF-8)."""
    import h5py

    return h5py.string_dtype() if isinstance(dt, str) and dt == "str" else dt


#: gzip level of the A-scan chunks (1: noise does not compress much better at 9).
GZIP_LEVEL = 1
#: A chunk is stored deflated only if a probe of it deflates to at most this fraction;
#: noisy float32 A-scans deflate to about 0.9 at ~50 MB/s, which costs more time than
#: the 10 % of disk it saves. Quantised (ADC) records deflate far better and are kept so.
DEFLATE_WORTH = 0.8
#: Leading samples of each A-scan of a chunk that the probe deflates.
PROBE_SAMPLES = 2048
#: HDF5 filter mask of a chunk stored raw: both filters of the pipeline (shuffle 0,
#: deflate 1) skipped. Every HDF5 reader honours a chunk's own mask.
RAW_CHUNK_MASK = 0b11
#: Poses whose truth rows and progress the writer stores together.
FLUSH_POSES = 8


class RawChunk(bytes):
    """An A-scan chunk stored without the filters (:data:`RAW_CHUNK_MASK`)."""


def encode_chunk(ascan: NDArray[np.float32], index: int) -> bytes:
    """Pose ``index``'s A-scans (arrangement, receiver, time) float32 as a finished HDF5
    chunk: byte shuffle then deflate, the filter pipeline of the ``ascan`` dataset, or,
    where a probe says that deflating does not pay (:data:`DEFLATE_WORTH`), the raw
    little-endian bytes as a :class:`RawChunk`. Workers call this so that compression
    runs in parallel; the writer stores the bytes as they are. A-scans holding NaN or Inf
    are refused (:func:`check_pose_ascans`): every A-scan a dataset holds has passed
    through here."""
    check_pose_ascans(index, ascan)
    a = np.ascontiguousarray(ascan, dtype="<f4")
    rows = a.reshape(-1, a.shape[-1])
    probe = np.ascontiguousarray(rows[:, :PROBE_SAMPLES])
    sample = probe.view(np.uint8).reshape(-1, 4).T.tobytes()
    if len(zlib.compress(sample, GZIP_LEVEL)) > DEFLATE_WORTH * len(sample):
        return RawChunk(a.tobytes())
    shuffled = a.view(np.uint8).reshape(-1, 4).T.tobytes()
    return zlib.compress(shuffled, GZIP_LEVEL)


def part_path(path: Path) -> Path:
    """The temporary file a run writes before the atomic rename."""
    return path.with_name(path.name + ".part")


def _scale(ds: Any, name: str, dimid: int, phony: bool = False) -> None:
    ds.make_scale(f"{_PHONY}{len(ds):10d}" if phony else name)
    ds.attrs["_Netcdf4Dimid"] = np.int32(dimid)


def _phony_dim(g: Any, name: str, size: int, dimid: int, *, resizable: bool = False) -> Any:
    ds = g.create_dataset(name, shape=(size,), dtype="f4", maxshape=(None,) if resizable else None)
    _scale(ds, name, dimid, phony=True)
    return ds


@dataclass(frozen=True)
class DatasetContent:
    """Everything a dataset file holds besides the A-scans and arrival truth rows
    (written by :meth:`DatasetWriter.open`; docs/dataset.md).

    Attributes
    ----------
    attrs : dict, root attributes (``scenario_toml``, ``seed``, ``software``, ...)
    The field names are the file's variable names (:data:`VARIABLES`), as in
    :class:`Dataset`, the reader's view of the same file.

    time : (T,) s; pose : (P, 3) believed poses, m, m, rad; arrangement : (A,) rad
    receiver_offset : (R, 2) m; generator_offset : (2,) m (sensor frame)
    excitation : (E,) samples; reference : (N,) noise-free reference echo
    reflectors : columns of ``truth/reflectors`` (:data:`REFLECTOR_COLUMNS`)
    truth_pose : (P, 3) or None, ``truth/pose`` (true poses) when odometry errors are
    simulated
    """

    attrs: dict[str, Any]
    time: NDArray[np.float64]
    pose: NDArray[np.float64]
    arrangement: NDArray[np.float64]
    receiver_offset: NDArray[np.float64]
    generator_offset: NDArray[np.float64]
    excitation: NDArray[np.float64]
    reference: NDArray[np.float64]
    reflectors: dict[str, NDArray[Any]]
    truth_pose: NDArray[np.float64] | None = None


def _lock_part(part: Path) -> int:
    """Open ``part`` (created empty if missing, never truncated) and take an exclusive
    flock on it; returns the descriptor that holds the lock. Another process holding it
    raises :class:`~gwcore.errors.OutputError` at once."""
    import fcntl

    for _ in range(10):
        try:
            fd = os.open(part, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as e:
            raise OutputError(f"{part}: cannot open ({e.strerror})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise OutputError(
                f"{part}: another run is writing this dataset; wait for it or choose another output"
            ) from None
        try:  # the holder may have renamed the file away before we locked it
            if os.path.samestat(os.fstat(fd), os.stat(part)):
                return fd
        except FileNotFoundError:
            pass
        os.close(fd)
    raise OutputError(f"{part}: the file keeps changing under this run")


class DatasetWriter:
    """Write a dataset pose by pose.

    Use :meth:`open` (create or resume), then :meth:`write_pose` for each pose in order
    from :attr:`poses_done`, then :meth:`finish` (atomic rename) or :meth:`close`.
    """

    def __init__(self, f: Any, path: Path) -> None:
        self._f = f
        #: arrival truth rows of the poses whose chunk is stored but whose rows and
        #: progress wait for the next group of FLUSH_POSES
        self._pending: list[dict[str, NDArray[Any]]] = []
        self.path = path
        self._lock: int | None = None  # the fd holding the writer's flock

    # ---- construction ------------------------------------------------------------------
    @classmethod
    def open(cls, path: Path, content: DatasetContent, *, resume: bool = False) -> DatasetWriter:
        """Create ``PATH.part`` or, with ``resume``, reopen a matching one.

        A partial file whose ``scenario_toml`` or ``seed`` differ from ``attrs`` is not
        resumed: :class:`~gwcore.errors.OutputError` says so. A partial file that
        cannot be opened (killed mid-write) is started afresh.
        """
        import h5py

        path = Path(path)
        part = part_path(path)
        if not path.parent.is_dir():
            raise OutputError(f"{path}: output folder does not exist")
        # One writer per file: an exclusive flock on PATH.part, taken before the file is
        # read or truncated (another run holding it is refused at once; the kernel
        # releases it when its holder dies, so a killed run can still be resumed). HDF5's
        # own lock is off because this one stands for it.
        lock = _lock_part(part)
        if resume and part.stat().st_size > 0:
            try:
                f = h5py.File(part, "r+", locking=False)
            except OSError:
                f = None
            if f is not None:
                for key in ("scenario_toml", "seed", "software"):
                    if f.attrs.get(key) != content.attrs.get(key):
                        f.close()
                        os.close(lock)
                        raise OutputError(
                            f"{part}: cannot resume, its {key} differs from this run's; "
                            "delete it or run without resume"
                        )
                w = cls(f, path)
                w._lock = lock
                try:
                    w._truncate_to_progress()
                    w._check_finished_poses()
                    return w
                except (OSError, KeyError, ValueError):
                    # killed mid-write beyond repair: the poses are recomputed from 0
                    f.close()
        try:
            f = h5py.File(part, "w", track_order=True, locking=False)
            cls._create(f, content)
        except BaseException:
            if "f" in locals():
                f.close()
            part.unlink(missing_ok=True)
            os.close(lock)
            raise
        f.flush()
        w = cls(f, path)
        w._lock = lock
        return w

    @staticmethod
    def _create(f: Any, dc: DatasetContent) -> None:
        import h5py

        f.attrs["format"] = FORMAT
        f.attrs["format_version"] = np.int64(FORMAT_VERSION)
        for k, v in dc.attrs.items():
            f.attrs[k] = v
        P, A, R, T = len(dc.pose), len(dc.arrangement), len(dc.receiver_offset), len(dc.time)
        pose = f.create_dataset("pose", data=np.asarray(dc.pose, np.float64))
        _scale(pose, "pose", 0)
        arr = f.create_dataset("arrangement", data=np.asarray(dc.arrangement, np.float64))
        _scale(arr, "arrangement", 1)
        arr.attrs["units"] = "rad"
        rec = _phony_dim(f, "receiver", R, 2)
        tim = f.create_dataset("time", data=np.asarray(dc.time, np.float64))
        _scale(tim, "time", 3)
        tim.attrs["units"] = "s"
        comp = _phony_dim(f, "pose_component", 3, 4)
        xy = _phony_dim(f, "xy", 2, 5)
        ext = _phony_dim(f, "excitation_time", len(dc.excitation), 6)
        pose.attrs["_Netcdf4Coordinates"] = np.array([0, 4], dtype=np.int32)
        pose.attrs["units"] = "m, m, rad"
        pose.attrs["description"] = "believed pose (odometry): x, y, heading"

        a = f.create_dataset(
            "ascan",
            shape=(P, A, R, T),
            dtype=np.float32,
            chunks=(1, A, R, T),
            compression="gzip",
            compression_opts=1,
            shuffle=True,
            fillvalue=np.float32(0),
        )
        a.attrs["units"] = "reference units (noise-free reference echo peak = 1)"
        for i, s in enumerate((pose, arr, rec, tim)):
            a.dims[i].attach_scale(s)
        ro = f.create_dataset("receiver_offset", data=np.asarray(dc.receiver_offset, np.float64))
        ro.dims[0].attach_scale(rec)
        ro.dims[1].attach_scale(xy)
        ro.attrs["units"] = "m"
        go = f.create_dataset("generator_offset", data=np.asarray(dc.generator_offset, np.float64))
        go.dims[0].attach_scale(xy)
        go.attrs["units"] = "m"
        ex = f.create_dataset("excitation", data=np.asarray(dc.excitation, np.float64))
        ex.dims[0].attach_scale(ext)
        ref = f.create_dataset("reference", data=np.asarray(dc.reference, np.float32))
        ref.dims[0].attach_scale(_phony_dim(f, "reference_time", len(dc.reference), 7))
        ref.attrs["description"] = (
            "noise-free reference echo: free edge at normal incidence, reference_distance "
            "from the generator, on axis, monostatic; samples from t = 0 at sample_rate"
        )
        ref.attrs["units"] = a.attrs["units"]

        truth = f.create_group("truth", track_order=True)
        if dc.truth_pose is not None:
            tp = truth.create_dataset("pose", data=np.asarray(dc.truth_pose, np.float64))
            tp.dims[0].attach_scale(pose)
            tp.dims[1].attach_scale(comp)
        g = truth.create_group("arrivals", track_order=True)
        row = _phony_dim(g, "row", 0, 0, resizable=True)
        for name, dt in ARRIVAL_COLUMNS.items():
            c = g.create_dataset(
                name,
                shape=(0,),
                maxshape=(None,),
                dtype=_h5_dtype(dt),
                chunks=(4096,),
                compression="gzip",
                compression_opts=1,
            )
            c.dims[0].attach_scale(row)
        g["time"].attrs["units"] = "s"
        g["path_length"].attrs["units"] = "m"
        rg = truth.create_group("reflectors", track_order=True)
        n = len(dc.reflectors["id"])
        rrow = _phony_dim(rg, "segment", n, 0)
        for name, values in dc.reflectors.items():
            if values.dtype.kind in "US":
                c = rg.create_dataset(name, data=values.astype(object), dtype=h5py.string_dtype())
            else:
                c = rg.create_dataset(name, data=values)
            c.dims[0].attach_scale(rrow)
        f.attrs[PROGRESS_ATTR] = np.int64(0)
        f.attrs[ROWS_ATTR] = np.int64(0)

    # ---- writing -----------------------------------------------------------------------
    @property
    def poses_done(self) -> int:
        """Number of leading poses already written (the last up to FLUSH_POSES - 1 of them
        may still wait in memory for their truth rows and progress: :meth:`flush`)."""
        return int(self._f.attrs[PROGRESS_ATTR]) + len(self._pending)

    def _check_finished_poses(self) -> None:
        """Read back every finished A-scan chunk and truth row (raises if the kill damaged
        one: a compressed chunk rewritten in place is not atomic)."""
        a = self._f["ascan"]
        for i in range(self.poses_done):
            a.id.read_direct_chunk((i, 0, 0, 0))
        rows = int(self._f.attrs[ROWS_ATTR])
        g = self._f["truth/arrivals"]
        for name in ARRIVAL_COLUMNS:
            g[name][:rows]

    def _truncate_to_progress(self) -> None:
        """Keep exactly the truth rows of the finished poses.

        The row count is derived from the ``pose`` column (rows are written in pose
        order), not trusted from the ``_arrival_rows`` attribute alone: a kill between
        the two progress attributes would otherwise leave a finished-looking row count
        for an unfinished pose, whose rows the resumed run would then write again.
        """
        g = self._f["truth/arrivals"]
        pose = np.asarray(g["pose"][: int(self._f.attrs[ROWS_ATTR])])
        rows = int(np.searchsorted(pose, self.poses_done, side="left"))
        for name in (*ARRIVAL_COLUMNS, "row"):
            g[name].resize((rows,))
        self._f.attrs[ROWS_ATTR] = np.int64(rows)

    def write_pose(
        self, index: int, ascan: NDArray[np.float32] | bytes, arrivals: dict[str, NDArray[Any]]
    ) -> None:
        """Write pose ``index`` (must equal :attr:`poses_done`) and flush.

        ``ascan`` is the (arrangement, receiver, time) float32 array or its
        :func:`encode_chunk` bytes (stored as they are).
        """
        if index != self.poses_done:
            raise RuntimeError(
                f"poses must be written in order: expected {self.poses_done}, got {index}"
            )
        chunk = ascan if isinstance(ascan, bytes) else encode_chunk(ascan, index)
        mask = RAW_CHUNK_MASK if isinstance(chunk, RawChunk) else 0
        self._f["ascan"].id.write_direct_chunk((index, 0, 0, 0), chunk, filter_mask=mask)
        self._pending.append(arrivals)
        if len(self._pending) >= FLUSH_POSES:
            self.flush()

    def flush(self) -> None:
        """Write the truth rows and progress of the poses written since the last flush,
        then flush the file: a killed run resumes after the last flushed pose."""
        if not self._pending:
            return
        g = self._f["truth/arrivals"]
        old = int(self._f.attrs[ROWS_ATTR])
        cols = {name: np.concatenate([a[name] for a in self._pending]) for name in ARRIVAL_COLUMNS}
        new = old + len(cols["pose"])
        for name in (*ARRIVAL_COLUMNS, "row"):
            g[name].resize((new,))
        if new > old:
            for name in ARRIVAL_COLUMNS:
                g[name][old:new] = cols[name]
        self._f.flush()
        done = int(self._f.attrs[PROGRESS_ATTR]) + len(self._pending)
        self._f.attrs[ROWS_ATTR] = np.int64(new)
        self._f.attrs[PROGRESS_ATTR] = np.int64(done)
        self._f.flush()
        self._pending = []

    def finish(self) -> Path:
        """Remove the progress markers, close and atomically rename to the final path.

        A Ctrl-C meanwhile is held back until the rename is done: it never leaves a
        ``.part`` without its progress markers (which could not be resumed)."""
        self.flush()
        with uninterrupted():
            del self._f.attrs[PROGRESS_ATTR]
            del self._f.attrs[ROWS_ATTR]
            self._f.close()
            os.replace(part_path(self.path), self.path)
            self._unlock()
        return self.path

    def _unlock(self) -> None:
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def close(self) -> None:
        """Close without finishing (the partial file, every written pose flushed, stays for
        ``--resume``)."""
        if self._f.id.valid:
            self.flush()
            self._f.close()
        self._unlock()


def _read_table(group: Any) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name in group:
        d = group[name]
        if d.dtype.kind in "SO":
            out[name] = np.array(d.asstr()[()], dtype=str)
        else:
            out[name] = np.asarray(d[()])
    return out


def _read_block(d: Any, path: str, p0: int, p1: int) -> np.ndarray:
    """A-scans of poses p0..p1-1 as float32, checked finite; a chunk that cannot be
    decoded is a DatasetFormatError naming the poses."""
    try:
        block = np.asarray(d[p0:p1], dtype=np.float32)
    except OSError as e:
        raise DatasetFormatError(
            f"{path}: variable 'ascan' of poses {p0}-{p1 - 1} cannot be read ({os_reason(e)})"
        ) from None
    check_ascan_block(path, p0, block)
    return block


@dataclass(frozen=True)
class AScans:
    """Lazy (pose, arrangement, receiver, time) float32 A-scans backed by the HDF5 file.

    Indexing (``ascan[p]``, ``ascan[p, a, r]``, ``ascan[:10]``) reads only what is asked;
    ``np.asarray(ascan)`` or :meth:`load` reads everything. Every read is checked: NaN or
    Inf, or a chunk that cannot be decoded, raise :class:`DatasetFormatError`.
    """

    path: str
    shape: tuple[int, int, int, int]
    dtype: np.dtype[Any] = field(default_factory=lambda: np.dtype(np.float32))

    def __len__(self) -> int:
        return self.shape[0]

    @property
    def ndim(self) -> int:
        return 4

    def __getitem__(self, key: Any) -> np.ndarray:
        import h5py

        with h5py.File(self.path, "r") as f:
            try:
                a = np.asarray(f["ascan"][key], dtype=np.float32)
            except OSError as e:
                raise DatasetFormatError(
                    f"{self.path}: variable 'ascan' cannot be read ({os_reason(e)})"
                ) from None
        if not np.all(np.isfinite(a)):
            first = key[0] if isinstance(key, tuple) and key else key
            at = f" at pose {int(first)}" if isinstance(first, int | np.integer) else ""
            raise DatasetFormatError(f"{self.path}: variable 'ascan' holds NaN or Inf{at}")
        return a

    def load(self) -> np.ndarray:
        """All A-scans, (P, A, R, T) float32."""
        return self[()]

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        a = self.load()
        return a if dtype is None else a.astype(dtype)

    def iter_chunks(self, chunk: int = 16) -> Generator[tuple[int, np.ndarray], None, None]:
        """Yield ``(first_pose_index, block)`` with block (k <= chunk, A, R, T) float32,
        with the file open once."""
        import h5py

        with h5py.File(self.path, "r") as f:
            d = f["ascan"]
            for p0 in range(0, self.shape[0], chunk):
                yield p0, _read_block(d, self.path, p0, min(p0 + chunk, self.shape[0]))

    def iter_poses(self, *, chunk: int = 16) -> Iterator[tuple[int, np.ndarray]]:
        """Yield ``(pose_index, block)`` with block (A, R, T) float32, reading ``chunk``
        poses at a time with the file open once."""
        for p0, block in self.iter_chunks(chunk):
            for k in range(block.shape[0]):
                yield p0 + k, block[k]


@dataclass(frozen=True)
class Truth:
    """Ground truth of a simulated dataset.

    Attributes
    ----------
    arrivals : dict of str -> 1-D ndarray
        Table ``truth/arrivals`` (columns of equal length; strings as numpy ``str``).
    reflectors : dict of str -> 1-D ndarray
        Table ``truth/reflectors`` (``x0 y0 x1 y1`` m, ``kind``, ``id``, ``group``...).
    pose : (P, 3) float64 or None
        True pose (x m, y m, heading rad) where it differs from the believed pose.
    """

    arrivals: dict[str, np.ndarray]
    reflectors: dict[str, np.ndarray]
    pose: np.ndarray | None


def scenario_section(attrs: dict[str, Any], name: str, where: str) -> dict[str, Any]:
    """Table ``name`` (e.g. ``"mapping"``) of a dataset's ``scenario_toml`` attribute.

    The one place the attribute is parsed; ``{}`` when the dataset has no scenario (a
    measured dataset) or the scenario has no such table.

    Raises
    ------
    DatasetFormatError : the attribute is not valid TOML, or the table is not a table.
    """
    import tomllib

    text = attrs.get("scenario_toml")
    if not text:
        return {}
    try:
        doc = tomllib.loads(str(text))
    except tomllib.TOMLDecodeError as e:
        raise DatasetFormatError(f"{where}: attribute 'scenario_toml' is not TOML ({e})") from None
    table = doc.get(name, {})
    if not isinstance(table, dict):
        raise DatasetFormatError(f"{where}: attribute 'scenario_toml': {name!r} is not a table")
    return table


def read_truth(path: str | os.PathLike[str]) -> Truth | None:
    """The ``truth`` group of a dataset file, or None when it has none.

    Raises
    ------
    DatasetFormatError : the group cannot be read (named).
    """
    p = os.fspath(path)
    with open_checked(p, FORMAT, FORMAT_VERSION, what="dataset", error=DatasetFormatError) as f:
        if "truth" not in f:
            return None
        g = f["truth"]
        try:
            arrivals = _read_table(g["arrivals"]) if "arrivals" in g else {}
            reflectors = _read_table(g["reflectors"]) if "reflectors" in g else {}
            tpose = np.asarray(g["pose"][()], dtype=np.float64) if "pose" in g else None
        except (OSError, KeyError, TypeError, ValueError) as e:
            raise DatasetFormatError(f"{p}: group 'truth' cannot be read ({e})") from None
    return Truth(arrivals=arrivals, reflectors=reflectors, pose=tpose)


@dataclass(frozen=True)
class Dataset:
    """A dataset file as plain arrays.

    Attributes
    ----------
    path : str
        The file read.
    ascan : AScans
        Lazy (P, A, R, T) float32 A-scans.
    time : (T,) float64
        Sample times, s, from excitation start.
    pose : (P, 3) float64
        Believed poses: x m, y m, heading rad.
    arrangement : (A,) float64
        EMAT-set directions relative to the heading, rad.
    receiver_offset : (R, 2) float64
        Receiver positions in the sensor frame, m.
    generator_offset : (2,) float64
        Generator position in the sensor frame, m.
    excitation : (E,) float64
        Excitation waveform at the sample rate.
    reference : (N,) float32 or None
        Noise-free reference A-scan (docs/dataset.md) from t = 0 at the sample rate,
        when the file has one (its own length: the reference echo may lie beyond the
        record).
    attrs : dict
        Root attributes among ``group_velocity`` (m/s), ``beta`` (rad), ``sample_rate``
        (Hz; derived from ``time`` when absent), ``dead_zone`` (s; 0 when absent),
        ``frequency`` (Hz), ``reference_distance`` (m), ``scenario_id``,
        ``scenario_toml``, ``seed``, ``software``; only those present (except the two
        defaults named). Every number was checked finite and in range.
    truth : Truth or None
        The ``truth`` group, read on first access (:func:`read_truth`).
    """

    path: str
    ascan: AScans
    time: np.ndarray
    pose: np.ndarray
    arrangement: np.ndarray
    receiver_offset: np.ndarray
    generator_offset: np.ndarray
    excitation: np.ndarray
    reference: np.ndarray | None
    attrs: dict[str, Any]

    @functools.cached_property
    def truth(self) -> Truth | None:
        """The ``truth`` group (arrivals, reflectors, true poses), or None."""
        return read_truth(self.path)

    def scenario_section(self, name: str) -> dict[str, Any]:
        """Table ``name`` of the ``scenario_toml`` attribute (:func:`scenario_section`)."""
        return scenario_section(self.attrs, name, self.path)

    @property
    def group_velocity(self) -> float:
        """Group velocity of the ranging mode, m/s."""
        return float(self.attrs["group_velocity"])

    @property
    def sample_rate(self) -> float:
        """Sample rate, Hz."""
        return float(self.attrs["sample_rate"])


def read_dataset(path: str | os.PathLike[str]) -> Dataset:
    """Read and validate a ``gwogm.dataset`` file (all but ``truth`` and the A-scans,
    which are read when used).

    Parameters
    ----------
    path : str or path-like
        The HDF5 file.

    Returns
    -------
    Dataset

    Raises
    ------
    DatasetFormatError
        The file is not HDF5, not a ``gwogm.dataset`` of version 1, unfinished, or one of
        its fields is missing, of the wrong dtype or shape, not finite, out of range or
        inconsistent with the others (:func:`gwcore.dataset_schema.validate_header`);
        one line naming the file and the field.
    FileNotFoundError
        The file does not exist.
    """
    p = os.fspath(path)
    with open_checked(p, FORMAT, FORMAT_VERSION, what="dataset", error=DatasetFormatError) as f:
        header = validate_header(f, p)
    v = header.variables

    def arr(name: str, dtype: Any = np.float64) -> np.ndarray:
        return np.asarray(v[name], dtype=dtype)

    return Dataset(
        path=p,
        ascan=AScans(path=p, shape=header.shape),
        time=arr("time"),
        pose=arr("pose"),
        arrangement=arr("arrangement"),
        receiver_offset=arr("receiver_offset"),
        generator_offset=arr("generator_offset"),
        excitation=arr("excitation"),
        reference=arr("reference", np.float32) if "reference" in v else None,
        attrs=header.attrs,
    )
