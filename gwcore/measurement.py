"""One pose's sensing as a value, and datasets made of any sequence of them.

A :class:`Measurement` is what a sensor returns at one pose: the A-scans of every
arrangement, the believed pose (odometry) and, from a simulator, the true pose and the
truth rows of the arrivals. The constants of the sensor (time axis, arrangements,
offsets, excitation, reference echo, root attributes) are a
:class:`~gwcore.dataset_file.DatasetContent` whose ``pose`` is ignored: the *header*.

- :func:`write_measurements` writes a dataset file from a header and measurements, so a
  run that chose its poses as it went (``gwogm explore``) is an ordinary dataset;
- :func:`measurements_dataset` is the same content as an in-memory
  :class:`~gwcore.dataset_file.Dataset`, which the mapper reads as it reads a file.

The floor holds this type so that the simulator (which makes measurements) and the
mapper (which consumes them) share it without importing each other (docs/design.md,
Imports).
"""

from __future__ import annotations

import os
from collections.abc import Generator, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .dataset_file import AScans, DatasetContent, DatasetWriter, part_path
from .dataset_file import Dataset as _Dataset
from .dataset_schema import ARRIVAL_COLUMNS, check_ascan_block
from .errors import InputError

__all__ = ["Measurement", "MemoryAScans", "measurements_dataset", "write_measurements"]


@dataclass(frozen=True)
class Measurement:
    """The sensing at one pose.

    Attributes
    ----------
    index : int
        Position in the sequence of measurements (0, 1, ...): the pose index of the
        dataset and of the per-pose random streams.
    pose : (3,) float64
        Believed pose (x m, y m, heading rad): what the odometry reports.
    ascan : (A, R, T) float32
        A-scans of every arrangement and receiver, reference units.
    true_pose : (3,) float64 or None
        Where the robot really was (simulated data with odometry errors), else None.
    arrivals : dict of 1-D arrays or None
        Truth rows of the arrivals (``truth/arrivals`` columns, ``pose`` = ``index``),
        simulated data only.
    """

    index: int
    pose: NDArray[np.float64]
    ascan: NDArray[np.float32]
    true_pose: NDArray[np.float64] | None = None
    arrivals: dict[str, NDArray[Any]] | None = None


def _empty_arrivals() -> dict[str, NDArray[Any]]:
    return {
        k: np.zeros(0, dtype=object if k in ("mode", "kind", "reflectors") else dt)
        for k, dt in ARRIVAL_COLUMNS.items()
    }


def _renumbered(arrivals: dict[str, NDArray[Any]] | None, index: int) -> dict[str, NDArray[Any]]:
    """The truth rows with their ``pose`` column set to ``index``."""
    if arrivals is None:
        return _empty_arrivals()
    out = dict(arrivals)
    out["pose"] = np.full(len(arrivals["pose"]), index, dtype=ARRIVAL_COLUMNS["pose"])
    return out


def _check(header: DatasetContent, measurements: Sequence[Measurement]) -> None:
    shape = (len(header.arrangement), len(header.receiver_offset), len(header.time))
    if not measurements:
        raise InputError("no measurements: a dataset needs at least one pose")
    for i, m in enumerate(measurements):
        if tuple(m.ascan.shape) != shape:
            raise InputError(
                f"measurement {i}: A-scans of shape {tuple(m.ascan.shape)}, the header "
                f"needs {shape}"
            )
        if np.asarray(m.pose).shape != (3,) or not np.all(np.isfinite(m.pose)):
            raise InputError(f"measurement {i}: pose must be 3 finite numbers (x, y, heading)")


def _true_poses(measurements: Sequence[Measurement]) -> NDArray[np.float64] | None:
    if all(m.true_pose is None for m in measurements):
        return None
    return np.array(
        [m.pose if m.true_pose is None else m.true_pose for m in measurements], dtype=np.float64
    )


def write_measurements(
    path: str | os.PathLike[str], header: DatasetContent, measurements: Iterable[Measurement]
) -> Path:
    """Write a dataset file of ``measurements`` in their order (pose i = the i-th).

    ``header`` gives everything but the poses and A-scans (its ``pose`` and
    ``truth_pose`` are replaced by the measurements'). Written to ``PATH.part`` and
    renamed when complete (:class:`~gwcore.dataset_file.DatasetWriter`).

    Raises
    ------
    InputError
        No measurement, or one whose A-scans do not fit the header.
    """
    ms = list(measurements)
    _check(header, ms)
    content = replace(
        header,
        pose=np.array([m.pose for m in ms], dtype=np.float64),
        truth_pose=_true_poses(ms),
    )
    writer = DatasetWriter.open(Path(path), content)
    try:
        for i, m in enumerate(ms):
            writer.write_pose(i, np.asarray(m.ascan, dtype=np.float32), _renumbered(m.arrivals, i))
    except BaseException:
        writer.close()
        part_path(Path(path)).unlink(missing_ok=True)
        raise
    return writer.finish()


@dataclass(frozen=True)
class MemoryAScans(AScans):
    """:class:`~gwcore.dataset_file.AScans` held in memory, (P, A, R, T) float32."""

    data: NDArray[np.float32] = field(
        default_factory=lambda: np.zeros((0, 0, 0, 0), dtype=np.float32)
    )

    def __getitem__(self, key: Any) -> np.ndarray:
        return np.asarray(self.data[key], dtype=np.float32)

    def iter_chunks(self, chunk: int = 16) -> Generator[tuple[int, np.ndarray], None, None]:
        for p0 in range(0, self.shape[0], chunk):
            block = np.ascontiguousarray(self.data[p0 : p0 + chunk], dtype=np.float32)
            check_ascan_block(self.path, p0, block)
            yield p0, block


def _plain(v: Any) -> Any:
    """A root attribute as the reader returns it (NumPy scalars as Python numbers)."""
    return v.item() if isinstance(v, np.generic) else v


def measurements_dataset(
    header: DatasetContent, measurements: Sequence[Measurement], *, path: str = "<memory>"
) -> _Dataset:
    """The :class:`~gwcore.dataset_file.Dataset` that :func:`write_measurements` would
    write and ``read_dataset`` read back, in memory (the same arrays and dtypes; no
    truth). ``path`` names it in messages."""
    ms = list(measurements)
    _check(header, ms)
    data = np.stack([np.asarray(m.ascan, dtype=np.float32) for m in ms])
    attrs = {k: _plain(v) for k, v in header.attrs.items()}
    time = np.asarray(header.time, dtype=np.float64)
    attrs.setdefault("dead_zone", 0.0)
    if "sample_rate" not in attrs and time.size > 1:
        attrs["sample_rate"] = float(1.0 / (time[1] - time[0]))
    shape = (int(data.shape[0]), int(data.shape[1]), int(data.shape[2]), int(data.shape[3]))
    return _Dataset(
        path=path,
        ascan=MemoryAScans(path=path, shape=shape, data=data),
        time=time,
        pose=np.array([m.pose for m in ms], dtype=np.float64),
        arrangement=np.asarray(header.arrangement, dtype=np.float64),
        receiver_offset=np.asarray(header.receiver_offset, dtype=np.float64),
        generator_offset=np.asarray(header.generator_offset, dtype=np.float64),
        excitation=np.asarray(header.excitation, dtype=np.float64),
        reference=np.asarray(header.reference, dtype=np.float32),
        attrs=attrs,
    )
