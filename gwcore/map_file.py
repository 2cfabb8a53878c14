"""The ``gwogm.map`` file format (version 1, HDF5): schema, writer, reader, validator.

Layout (docs/design.md, "Map file"):

- root attributes ``format`` = ``"gwogm.map"``, ``format_version`` = 1 (an integer),
  ``source_dataset`` (path) and ``source_sha256`` (of the dataset file), and every
  mapping parameter prefixed ``param_`` (the parameters round-trip);
- ``log_odds`` (ny, nx) float32, row 0 at the bottom, with attributes ``origin`` (2,)
  float64 m (world position of the lower-left corner of cell (0, 0)) and
  ``resolution`` float64 m;
- group ``echoes``: one 1-D dataset per column of :data:`ECHO_DTYPES`, all of one
  length, and optionally ``label`` (:data:`ECHO_OPTIONAL_DTYPES`; maps written before it
  have none);
- group ``walls`` (optional; maps written before it have none): one 1-D dataset per
  column of :data:`WALL_DTYPES` (``x0, y0, x1, y1`` m, ``support`` cells, ``residual``
  m), one row per wall segment;
- group ``slam`` (optional; written by ``gwogm slam``, maps without it still read):
  ``pose`` (P, 3) float64, the corrected poses (x m, y m, heading rad) the map was built
  from, optionally ``sigma`` (P, 3) float64, their marginal stds (m, m, rad), and the
  attribute ``backend`` (the estimator's name).

The floor knows the arrays, not what ogm makes of them: :mod:`ogm.mapfile` turns a
:class:`MapContent` into an ``OccupancyMap`` (grid, echo table) and back.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from .atomic import atomic_path
from .errors import MapFormatError
from .h5 import open_checked, os_reason, plain, real_scalar, text_attr

__all__ = [
    "MAP_FORMAT",
    "MAP_FORMAT_VERSION",
    "ECHO_DTYPES",
    "ECHO_OPTIONAL_DTYPES",
    "WALL_DTYPES",
    "SLAM_GROUP",
    "PARAM_PREFIX",
    "MapContent",
    "SlamContent",
    "write_map_content",
    "read_map_content",
]

MAP_FORMAT = "gwogm.map"
MAP_FORMAT_VERSION = 1
#: Prefix of the root attributes that hold mapping parameters.
PARAM_PREFIX = "param_"
#: Columns of the echo table, in file order, with their dtypes (docs/mapping.md).
ECHO_DTYPES: dict[str, Any] = {
    "pose": np.int32,
    "arrangement": np.int32,
    "direction": np.int8,
    "range": np.float64,
    "amplitude": np.float64,
    "t1": np.float64,
    "t2": np.float64,
    "snr_db": np.float64,
    "x": np.float64,
    "y": np.float64,
    "theta": np.float64,
}

#: Optional columns of the echo table: ``label``, the echo's class (docs/mapping.md,
#: section 2b, the label table; -1 = not classified).
ECHO_OPTIONAL_DTYPES: dict[str, Any] = {"label": np.int8}

#: Columns of the wall table, in file order, with their dtypes (docs/mapping.md).
WALL_DTYPES: dict[str, Any] = {
    "x0": np.float64,
    "y0": np.float64,
    "x1": np.float64,
    "y1": np.float64,
    "support": np.int32,
    "residual": np.float64,
}


#: Group of the corrected trajectory (docs/slam.md).
SLAM_GROUP = "slam"


@dataclass(frozen=True)
class SlamContent:
    """The ``slam`` group: corrected poses (P, 3) (m, m, rad), their marginal stds
    (P, 3) or None, and the back end's name."""

    pose: np.ndarray
    sigma: np.ndarray | None
    backend: str


@dataclass(frozen=True)
class MapContent:
    """Everything a map file holds, as arrays.

    Attributes
    ----------
    log_odds : (ny, nx) float32
    origin : (x0, y0) m, lower-left corner of cell (0, 0)
    resolution : m, cell size
    echoes : column -> 1-D array (:data:`ECHO_DTYPES`)
    params : mapping parameters (name -> value), without the prefix
    source_dataset : path of the dataset the map was made from
    source_sha256 : SHA-256 of that file
    walls : column -> 1-D array (:data:`WALL_DTYPES`), or None (no ``walls`` group)
    slam : SlamContent, or None (no ``slam`` group)
    """

    log_odds: np.ndarray
    origin: tuple[float, float]
    resolution: float
    echoes: dict[str, np.ndarray]
    params: dict[str, Any]
    source_dataset: str
    source_sha256: str
    walls: dict[str, np.ndarray] | None = None
    slam: SlamContent | None = None


def write_map_content(m: MapContent, path: str | os.PathLike[str]) -> None:
    """Write a map file atomically (a temporary file in the same folder, then rename)."""
    import h5py

    with atomic_path(path, suffix=".h5") as tmp, h5py.File(tmp, "w") as f:
        f.attrs["format"] = MAP_FORMAT
        f.attrs["format_version"] = MAP_FORMAT_VERSION
        f.attrs["source_dataset"] = m.source_dataset
        f.attrs["source_sha256"] = m.source_sha256
        for k, v in m.params.items():
            f.attrs[PARAM_PREFIX + k] = v
        d = f.create_dataset(
            "log_odds", data=m.log_odds.astype(np.float32), compression="gzip",
            compression_opts=4, shuffle=True,
        )  # fmt: skip
        d.attrs["origin"] = np.asarray(m.origin, dtype=np.float64)
        d.attrs["resolution"] = m.resolution
        g = f.create_group("echoes")
        for k, v in m.echoes.items():
            g[k] = v
        if m.walls is not None:
            w = f.create_group("walls")
            for k, dt in WALL_DTYPES.items():
                w[k] = np.asarray(m.walls[k], dtype=dt)
        if m.slam is not None:
            s = f.create_group(SLAM_GROUP)
            s["pose"] = np.asarray(m.slam.pose, dtype=np.float64)
            if m.slam.sigma is not None:
                s["sigma"] = np.asarray(m.slam.sigma, dtype=np.float64)
            s.attrs["backend"] = m.slam.backend


def _slam(f: Any, p: str) -> SlamContent | None:
    """The ``slam`` group, checked: ``pose`` (P, 3) finite reals, ``sigma`` the same
    shape and >= 0 when present."""
    import h5py

    if SLAM_GROUP not in f:
        return None
    g = f[SLAM_GROUP]
    if not isinstance(g, h5py.Group):
        raise MapFormatError(f"{p}: {SLAM_GROUP!r} must be a group, got a dataset")
    arrays: dict[str, np.ndarray] = {}
    for name in ("pose", "sigma"):
        if name not in g:
            if name == "pose":
                raise MapFormatError(f"{p}: {SLAM_GROUP!r} lacks 'pose'")
            continue
        d = g[name]
        if not isinstance(d, h5py.Dataset) or d.dtype.kind not in "fiu" or d.ndim != 2:
            raise MapFormatError(f"{p}: '{SLAM_GROUP}/{name}' must be a 2-D real array")
        a = np.asarray(d[()], dtype=np.float64)
        if a.shape[1] != 3 or a.shape[0] < 1 or not np.all(np.isfinite(a)):
            raise MapFormatError(
                f"{p}: '{SLAM_GROUP}/{name}' must be finite, shape (n_poses, 3), got {a.shape}"
            )
        arrays[name] = a
    sigma = arrays.get("sigma")
    if sigma is not None and (sigma.shape != arrays["pose"].shape or np.any(sigma < 0)):
        raise MapFormatError(f"{p}: '{SLAM_GROUP}/sigma' must be >= 0, shaped as 'pose'")
    backend = text_attr(g.attrs, "backend") if "backend" in g.attrs else ""
    return SlamContent(pose=arrays["pose"], sigma=sigma, backend=backend)


def _origin(d: Any, p: str) -> tuple[float, float]:
    raw = d.attrs["origin"]
    a = np.asarray(raw)
    if a.dtype.kind not in "fiu" or a.shape != (2,):
        what = "a string" if a.dtype.kind in "SOU" else f"dtype {a.dtype}, shape {a.shape}"
        raise MapFormatError(
            f"{p}: 'log_odds' attribute 'origin' must be 2 numbers (m), got {what}"
        )
    if not np.all(np.isfinite(a)):
        raise MapFormatError(f"{p}: 'log_odds' attribute 'origin' is not finite: {a.tolist()}")
    return float(a[0]), float(a[1])


def _log_odds(f: Any, p: str) -> tuple[np.ndarray, tuple[float, float], float]:
    import h5py

    if "log_odds" not in f or not isinstance(f["log_odds"], h5py.Dataset):
        raise MapFormatError(f"{p}: missing 'log_odds'")
    d = f["log_odds"]
    if d.dtype.kind != "f" or d.ndim != 2 or min(d.shape) < 1:
        raise MapFormatError(
            f"{p}: 'log_odds' must be a 2-D real grid, got dtype {d.dtype}, shape {d.shape}"
        )
    for a in ("origin", "resolution"):
        if a not in d.attrs:
            raise MapFormatError(f"{p}: 'log_odds' lacks attribute {a!r}")
    origin = _origin(d, p)
    res = real_scalar(
        d.attrs, "resolution", f"{p}: 'log_odds'", error=MapFormatError, low=0.0,
        low_open=True, unit="m",
    )  # fmt: skip
    try:
        lo = np.asarray(d[()], dtype=np.float32)
    except OSError as e:
        raise MapFormatError(f"{p}: 'log_odds' cannot be read ({os_reason(e)})") from None
    if not np.all(np.isfinite(lo)):
        bad = int(np.count_nonzero(~np.isfinite(lo)))
        raise MapFormatError(f"{p}: 'log_odds' holds {bad} NaN or Inf cell(s)")
    return lo, origin, res


def _echoes(f: Any, p: str) -> dict[str, np.ndarray]:
    import h5py

    g = f.get("echoes")
    group = isinstance(g, h5py.Group)
    present = {k: v for k, v in ECHO_OPTIONAL_DTYPES.items() if group and k in g}
    cols = _table(f, p, "echoes", {**ECHO_DTYPES, **present}, "echo")
    if "label" in cols and not np.all((cols["label"] >= -1) & (cols["label"] <= 127)):
        raise MapFormatError(f"{p}: echo column 'label' holds values outside -1..127")
    return cols


def _table(f: Any, p: str, group: str, dtypes: dict[str, Any], what: str) -> dict[str, np.ndarray]:
    """A group of equal-length 1-D columns, checked against ``dtypes``."""
    import h5py

    if group not in f:
        raise MapFormatError(f"{p}: missing {group!r}")
    if not isinstance(f[group], h5py.Group):
        raise MapFormatError(f"{p}: {group!r} must be a group of columns, got a dataset")
    g = f[group]
    missing = [c for c in dtypes if c not in g]
    if missing:
        raise MapFormatError(f"{p}: {what} table lacks columns {missing}")
    cols: dict[str, np.ndarray] = {}
    for name, dt in dtypes.items():
        d = g[name]
        want = np.dtype(dt).kind
        ok_kind = isinstance(d, h5py.Dataset) and d.dtype.kind in ("iu" if want in "iu" else "fiu")
        if not ok_kind or d.ndim != 1:
            got = f"dtype {d.dtype}, {d.ndim}-D" if isinstance(d, h5py.Dataset) else "a group"
            kind = "integer" if want in "iu" else "real"
            raise MapFormatError(
                f"{p}: {what} column {name!r} must be a 1-D {kind} array, got {got}"
            )
        a = np.asarray(d[()])
        if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            raise MapFormatError(f"{p}: {what} column {name!r} holds NaN or Inf")
        if np.dtype(dt).kind in "iu" and a.size and a.dtype.kind in "iu":
            info = np.iinfo(dt)
            if int(a.min()) < info.min or int(a.max()) > info.max:
                raise MapFormatError(
                    f"{p}: {what} column {name!r} holds values outside its type {np.dtype(dt)}"
                )
        cols[name] = a.astype(dt, copy=False)
    lengths = {len(a) for a in cols.values()}
    if len(lengths) != 1:
        raise MapFormatError(f"{p}: {what} columns differ in length: {sorted(lengths)}")
    return cols


def _params(f: Any) -> dict[str, Any]:
    params: dict[str, Any] = {}
    for k, v in f.attrs.items():
        if k.startswith(PARAM_PREFIX):
            v = plain(v)
            if isinstance(v, np.ndarray):
                v = tuple(v.tolist())
            params[k[len(PARAM_PREFIX) :]] = v
    return params


def read_map_content(path: str | os.PathLike[str]) -> MapContent:
    """Read and validate a map file.

    Raises
    ------
    FileNotFoundError : no such file
    MapFormatError : not a ``gwogm.map`` of version 1, or a field is missing, of the
        wrong type or shape, or not finite; one line naming the file and the field.
    """
    p = os.fspath(path)
    with open_checked(p, MAP_FORMAT, MAP_FORMAT_VERSION, what="map", error=MapFormatError) as f:
        lo, origin, res = _log_odds(f, p)
        return MapContent(
            log_odds=lo,
            origin=origin,
            resolution=res,
            echoes=_echoes(f, p),
            params=_params(f),
            source_dataset=text_attr(f.attrs, "source_dataset"),
            source_sha256=text_attr(f.attrs, "source_sha256"),
            walls=_table(f, p, "walls", WALL_DTYPES, "wall") if "walls" in f else None,
            slam=_slam(f, p),
        )
