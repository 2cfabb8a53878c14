"""Reader of ``gwogm.dataset`` files (DESIGN section 6, ``docs/dataset.md``).

The reader returns plain NumPy arrays and a lazy A-scan accessor, so that a file with
10 000 poses is never loaded at once. It knows nothing about the simulator: any file that
follows the format, measured or simulated, reads the same way.

Examples
--------
>>> ds = read_dataset("data.h5")                      # doctest: +SKIP
>>> ds.ascan.shape                                    # doctest: +SKIP
(152, 3, 2, 20000)
>>> for p, block in ds.ascan.iter_poses():            # block: (A, R, T) float32
...     pass                                          # doctest: +SKIP
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Generator, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import DatasetFormatError

__all__ = ["AScans", "Dataset", "Truth", "read_dataset", "sha256_of", "FORMAT", "FORMAT_VERSION"]

FORMAT = "gwogm.dataset"
FORMAT_VERSION = 1

#: Variables every dataset must hold, with their number of dimensions.
_REQUIRED_VARS: dict[str, int] = {
    "ascan": 4,
    "time": 1,
    "pose": 2,
    "arrangement": 1,
    "receiver_offset": 2,
    "generator_offset": 1,
    "excitation": 1,
}
#: Root attributes every dataset must hold (the two that mapping needs, DESIGN 6).
_REQUIRED_ATTRS = ("group_velocity", "beta")
#: Root attributes copied into :attr:`Dataset.attrs` when present.
_KNOWN_ATTRS = (
    "group_velocity",
    "beta",
    "sample_rate",
    "dead_zone",
    "frequency",
    "reference_distance",
    "scenario_id",
    "scenario_toml",
    "seed",
    "software",
)


def _plain(value: Any) -> Any:
    """HDF5 attribute value -> Python scalar / str / ndarray."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "SO":
            return np.array([v.decode() if isinstance(v, bytes) else str(v) for v in value])
        return value
    if isinstance(value, np.generic):
        return value.item()
    return value


@dataclass(frozen=True)
class AScans:
    """Lazy (pose, arrangement, receiver, time) float32 A-scans backed by the HDF5 file.

    Indexing (``ascan[p]``, ``ascan[p, a, r]``, ``ascan[:10]``) reads only what is asked;
    ``np.asarray(ascan)`` or :meth:`load` reads everything.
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
            return np.asarray(f["ascan"][key], dtype=np.float32)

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
                yield p0, np.asarray(d[p0 : p0 + chunk], dtype=np.float32)

    def iter_poses(self, *, chunk: int = 16) -> Iterator[tuple[int, np.ndarray]]:
        """Yield ``(pose_index, block)`` with block (A, R, T) float32, reading ``chunk``
        poses at a time with the file open once."""
        import h5py

        with h5py.File(self.path, "r") as f:
            d = f["ascan"]
            for p0 in range(0, self.shape[0], chunk):
                block = np.asarray(d[p0 : p0 + chunk], dtype=np.float32)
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
        Noise-free reference A-scan (DESIGN 5.6) from t = 0 at the sample rate, when the
        file has one (its own length: the reference echo may lie beyond the record).
    attrs : dict
        Root attributes among ``group_velocity`` (m/s), ``beta`` (rad), ``sample_rate``
        (Hz; derived from ``time`` when absent), ``dead_zone`` (s; 0 when absent),
        ``frequency`` (Hz), ``reference_distance`` (m), ``scenario_id``,
        ``scenario_toml``, ``seed``, ``software``; only those present (except the two
        defaults named).
    truth : Truth or None
        The ``truth`` group, when present.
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
    truth: Truth | None

    @property
    def group_velocity(self) -> float:
        """Group velocity of the ranging mode, m/s."""
        return float(self.attrs["group_velocity"])

    @property
    def sample_rate(self) -> float:
        """Sample rate, Hz."""
        return float(self.attrs["sample_rate"])


def _read_table(group: Any) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name in group:
        d = group[name]
        if d.dtype.kind in "SO":
            out[name] = np.array(d.asstr()[()], dtype=str)
        else:
            out[name] = np.asarray(d[()])
    return out


def read_dataset(path: str | os.PathLike[str]) -> Dataset:
    """Read a ``gwogm.dataset`` file.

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
        The file is not HDF5, is not a ``gwogm.dataset`` of version 1, or lacks a
        required variable or attribute, or its shapes disagree; the message names the
        file and what is wrong.
    FileNotFoundError
        The file does not exist.
    """
    import h5py

    p = os.fspath(path)
    if not os.path.exists(p):
        raise FileNotFoundError(2, "No such file", p)
    try:
        f = h5py.File(p, "r")
    except OSError as e:
        raise DatasetFormatError(f"{p}: not an HDF5 file ({e})") from None
    with f:
        fmt = _plain(f.attrs.get("format", None))
        if fmt != FORMAT:
            got = "no 'format' attribute" if fmt is None else f"format is {fmt!r}"
            raise DatasetFormatError(f"{p}: not a gwogm dataset ({got}; expected {FORMAT!r})")
        ver = _plain(f.attrs.get("format_version", None))
        if ver is None:
            raise DatasetFormatError(f"{p}: missing root attribute 'format_version'")
        try:
            ver_ok = int(ver) == FORMAT_VERSION
        except (TypeError, ValueError):
            ver_ok = False
        if not ver_ok:
            raise DatasetFormatError(
                f"{p}: format_version is {ver!r}; this reader reads version {FORMAT_VERSION}"
            )
        for a in _REQUIRED_ATTRS:
            if a not in f.attrs:
                raise DatasetFormatError(f"{p}: missing root attribute {a!r}")
        for name, ndim in _REQUIRED_VARS.items():
            if name not in f or not isinstance(f[name], h5py.Dataset):
                raise DatasetFormatError(f"{p}: missing required variable {name!r}")
            if f[name].ndim != ndim:
                raise DatasetFormatError(
                    f"{p}: variable {name!r} has {f[name].ndim} dimensions; expected {ndim}"
                )
        shape = tuple(int(n) for n in f["ascan"].shape)
        time = np.asarray(f["time"][()], dtype=np.float64)
        pose = np.asarray(f["pose"][()], dtype=np.float64)
        arrangement = np.asarray(f["arrangement"][()], dtype=np.float64)
        rx = np.asarray(f["receiver_offset"][()], dtype=np.float64)
        gen = np.asarray(f["generator_offset"][()], dtype=np.float64)
        exc = np.asarray(f["excitation"][()], dtype=np.float64)
        checks = [
            ("pose", pose.shape, (shape[0], 3)),
            ("arrangement", arrangement.shape, (shape[1],)),
            ("receiver_offset", rx.shape, (shape[2], 2)),
            ("time", time.shape, (shape[3],)),
            ("generator_offset", gen.shape, (2,)),
        ]
        for name, got_shape, want in checks:
            if got_shape != want:
                raise DatasetFormatError(
                    f"{p}: variable {name!r} has shape {got_shape}; expected {want} "
                    f"from ascan shape {shape}"
                )
        reference = None
        if "reference" in f:
            reference = np.asarray(f["reference"][()], dtype=np.float32)
            if reference.ndim != 1 or reference.size < 2:
                raise DatasetFormatError(
                    f"{p}: variable 'reference' has shape {reference.shape}; expected a 1-D "
                    "A-scan sampled from t = 0 at the sample rate"
                )
        attrs: dict[str, Any] = {k: _plain(f.attrs[k]) for k in _KNOWN_ATTRS if k in f.attrs}
        for k in ("group_velocity", "beta"):
            attrs[k] = float(attrs[k])
        if "sample_rate" not in attrs:
            if time.size < 2:
                raise DatasetFormatError(f"{p}: no 'sample_rate' attribute and < 2 time samples")
            attrs["sample_rate"] = float((time.size - 1) / (time[-1] - time[0]))
        attrs.setdefault("dead_zone", 0.0)
        truth = None
        if "truth" in f:
            g = f["truth"]
            arrivals = _read_table(g["arrivals"]) if "arrivals" in g else {}
            reflectors = _read_table(g["reflectors"]) if "reflectors" in g else {}
            tpose = np.asarray(g["pose"][()], dtype=np.float64) if "pose" in g else None
            truth = Truth(arrivals=arrivals, reflectors=reflectors, pose=tpose)
    return Dataset(
        path=p,
        ascan=AScans(path=p, shape=shape),  # type: ignore[arg-type]
        time=time,
        pose=pose,
        arrangement=arrangement,
        receiver_offset=rx,
        generator_offset=gen,
        excitation=exc,
        reference=reference,
        attrs=attrs,
        truth=truth,
    )


def sha256_of(path: str | os.PathLike[str]) -> str:
    """Hex SHA-256 of a file's bytes, read in 1 MiB blocks."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
