"""Streaming, atomic, resumable writer of the dataset file (DESIGN section 6).

Layout and dimension names follow docs/dataset.md. The file is readable by plain h5py
and by ``xarray.open_dataset(path, engine="h5netcdf")``: dimension scales carry netCDF-4
dimension ids, and the 2-D ``pose`` variable is declared as the coordinate variable of
dimension ``pose`` through ``_Netcdf4Coordinates`` (as netCDF-4 does for 2-D coordinate
variables), so both ``f["pose"].shape == (P, 3)`` and ``ds.ascan.dims[0] == "pose"`` hold.

Writing goes to ``PATH.part`` in the same folder; finished poses are flushed one by one
with a progress counter, and only a complete file is renamed to ``PATH``. An interrupted
run is resumed from the counter (:meth:`DatasetWriter.open`).
"""

from __future__ import annotations

import os
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np
from numpy.typing import NDArray

from scenarios import Reflectors

from .errors import SimulationInputError

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "ARRIVAL_COLUMNS",
    "DatasetContent",
    "DatasetWriter",
    "encode_chunk",
    "part_path",
    "reflector_columns",
]

FORMAT = "gwogm.dataset"
FORMAT_VERSION = 1
_PHONY = "This is a netCDF dimension but not a netCDF variable."
#: Column name -> dtype of ``truth/arrivals``.
ARRIVAL_COLUMNS: dict[str, Any] = {
    "pose": np.int32,
    "arrangement": np.int32,
    "receiver": np.int32,
    "mode": h5py.string_dtype(),
    "kind": h5py.string_dtype(),
    "order": np.int32,
    "time": np.float64,
    "amplitude": np.float64,
    "path_length": np.float64,
    "reflectors": h5py.string_dtype(),
}
_PROGRESS = "_poses_done"
_ROWS = "_arrival_rows"


#: gzip level of the A-scan chunks (1: noise does not compress much better at 9).
GZIP_LEVEL = 1


def encode_chunk(ascan: NDArray[np.float32]) -> bytes:
    """One pose's A-scans (arrangement, receiver, time) float32 as a finished HDF5 chunk:
    byte shuffle then deflate, the filter pipeline of the ``ascan`` dataset. Workers call
    this so that compression runs in parallel; the writer stores the bytes as they are."""
    a = np.ascontiguousarray(ascan, dtype="<f4")
    shuffled = a.view(np.uint8).reshape(-1, 4).T.tobytes()
    return zlib.compress(shuffled, GZIP_LEVEL)


def reflector_columns(refl: Reflectors) -> dict[str, NDArray[Any]]:
    """The ``truth/reflectors`` table (column -> array) of a scenario's reflectors."""
    return {
        "x0": refl.x0,
        "y0": refl.y0,
        "x1": refl.x1,
        "y1": refl.y1,
        "kind": np.array(refl.kind, dtype=str),
        "id": refl.id.astype(np.int32),
        "group": refl.group.astype(np.int32),
    }


def part_path(path: Path) -> Path:
    """The temporary file a run writes before the atomic rename."""
    return path.with_name(path.name + ".part")


def _scale(ds: h5py.Dataset, name: str, dimid: int, phony: bool = False) -> None:
    ds.make_scale(f"{_PHONY}{len(ds):10d}" if phony else name)
    ds.attrs["_Netcdf4Dimid"] = np.int32(dimid)


def _phony_dim(
    g: h5py.Group, name: str, size: int, dimid: int, *, resizable: bool = False
) -> h5py.Dataset:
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
    time : (T,) s; poses : (P, 3) believed poses, m, m, rad; arrangements : (A,) rad
    receiver_offset : (R, 2) m; generator_offset : (2,) m (sensor frame)
    excitation : (E,) samples; reference : (N,) noise-free reference echo
    reflectors : columns of ``truth/reflectors`` (:func:`reflector_columns`)
    true_poses : (P, 3) or None, ``truth/pose`` when odometry errors are simulated
    """

    attrs: dict[str, Any]
    time: NDArray[np.float64]
    poses: NDArray[np.float64]
    arrangements: NDArray[np.float64]
    receiver_offset: NDArray[np.float64]
    generator_offset: NDArray[np.float64]
    excitation: NDArray[np.float64]
    reference: NDArray[np.float64]
    reflectors: dict[str, NDArray[Any]]
    true_poses: NDArray[np.float64] | None = None


class DatasetWriter:
    """Write a dataset pose by pose.

    Use :meth:`open` (create or resume), then :meth:`write_pose` for each pose in order
    from :attr:`poses_done`, then :meth:`finish` (atomic rename) or :meth:`close`.
    """

    def __init__(self, f: h5py.File, path: Path) -> None:
        self._f = f
        self.path = path

    # ---- construction ------------------------------------------------------------------
    @classmethod
    def open(cls, path: Path, content: DatasetContent, *, resume: bool = False) -> DatasetWriter:
        """Create ``PATH.part`` or, with ``resume``, reopen a matching one.

        A partial file whose ``scenario_toml`` or ``seed`` differ from ``attrs`` is not
        resumed: :class:`~gwsim.errors.SimulationInputError` says so. A partial file that
        cannot be opened (killed mid-write) is started afresh.
        """
        path = Path(path)
        part = part_path(path)
        if not path.parent.is_dir():
            raise SimulationInputError(f"{path}: output folder does not exist")
        if resume and part.exists():
            try:
                f = h5py.File(part, "r+")
            except OSError:
                f = None
            if f is not None:
                for key in ("scenario_toml", "seed", "software"):
                    if f.attrs.get(key) != content.attrs.get(key):
                        f.close()
                        raise SimulationInputError(
                            f"{part}: cannot resume, its {key} differs from this run's; "
                            "delete it or run without --resume"
                        )
                w = cls(f, path)
                try:
                    w._truncate_to_progress()
                    w._check_finished_poses()
                    return w
                except (OSError, KeyError, ValueError):
                    # killed mid-write beyond repair: the poses are recomputed from 0
                    f.close()
        f = h5py.File(part, "w", track_order=True)
        try:
            cls._create(f, content)
        except BaseException:
            f.close()
            part.unlink(missing_ok=True)
            raise
        f.flush()
        return cls(f, path)

    @staticmethod
    def _create(f: h5py.File, dc: DatasetContent) -> None:
        f.attrs["format"] = FORMAT
        f.attrs["format_version"] = np.int64(FORMAT_VERSION)
        for k, v in dc.attrs.items():
            f.attrs[k] = v
        P, A, R, T = len(dc.poses), len(dc.arrangements), len(dc.receiver_offset), len(dc.time)
        pose = f.create_dataset("pose", data=np.asarray(dc.poses, np.float64))
        _scale(pose, "pose", 0)
        arr = f.create_dataset("arrangement", data=np.asarray(dc.arrangements, np.float64))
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
        if dc.true_poses is not None:
            tp = truth.create_dataset("pose", data=np.asarray(dc.true_poses, np.float64))
            tp.dims[0].attach_scale(pose)
            tp.dims[1].attach_scale(comp)
        g = truth.create_group("arrivals", track_order=True)
        row = _phony_dim(g, "row", 0, 0, resizable=True)
        for name, dt in ARRIVAL_COLUMNS.items():
            c = g.create_dataset(
                name,
                shape=(0,),
                maxshape=(None,),
                dtype=dt,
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
        f.attrs[_PROGRESS] = np.int64(0)
        f.attrs[_ROWS] = np.int64(0)

    # ---- writing -----------------------------------------------------------------------
    @property
    def poses_done(self) -> int:
        """Number of leading poses already written and flushed."""
        return int(self._f.attrs[_PROGRESS])

    def _check_finished_poses(self) -> None:
        """Read back every finished A-scan chunk and truth row (raises if the kill damaged
        one: a compressed chunk rewritten in place is not atomic)."""
        a = self._f["ascan"]
        for i in range(self.poses_done):
            a.id.read_direct_chunk((i, 0, 0, 0))
        rows = int(self._f.attrs[_ROWS])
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
        pose = np.asarray(g["pose"][: int(self._f.attrs[_ROWS])])
        rows = int(np.searchsorted(pose, self.poses_done, side="left"))
        for name in (*ARRIVAL_COLUMNS, "row"):
            g[name].resize((rows,))
        self._f.attrs[_ROWS] = np.int64(rows)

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
        chunk = ascan if isinstance(ascan, bytes) else encode_chunk(ascan)
        self._f["ascan"].id.write_direct_chunk((index, 0, 0, 0), chunk)
        g = self._f["truth/arrivals"]
        old = int(self._f.attrs[_ROWS])
        n = len(arrivals["pose"])
        new = old + n
        for name in (*ARRIVAL_COLUMNS, "row"):
            g[name].resize((new,))
        if n:
            for name in ARRIVAL_COLUMNS:
                g[name][old:new] = arrivals[name]
        self._f.flush()
        self._f.attrs[_ROWS] = np.int64(new)
        self._f.attrs[_PROGRESS] = np.int64(index + 1)
        self._f.flush()

    def finish(self) -> Path:
        """Remove the progress markers, close and atomically rename to the final path."""
        del self._f.attrs[_PROGRESS]
        del self._f.attrs[_ROWS]
        self._f.close()
        os.replace(part_path(self.path), self.path)
        return self.path

    def close(self) -> None:
        """Close without finishing (the partial file stays for ``--resume``)."""
        if self._f.id.valid:
            self._f.close()
