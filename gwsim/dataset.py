"""What the simulator adds to the dataset format: the truth tables of a scenario.

The format itself (schema, writer, reader) belongs to the floor,
:mod:`gwcore.dataset_schema` and :mod:`gwcore.dataset_file`; the simulator streams its
poses through :class:`gwcore.dataset_file.DatasetWriter`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from gwcore.dataset_file import DatasetContent, DatasetWriter, encode_chunk, part_path
from gwcore.dataset_schema import ARRIVAL_COLUMNS, FORMAT, FORMAT_VERSION, REFLECTOR_COLUMNS
from scenarios import Reflectors

__all__ = [
    "ARRIVAL_COLUMNS",
    "FORMAT",
    "FORMAT_VERSION",
    "DatasetContent",
    "DatasetWriter",
    "encode_chunk",
    "part_path",
    "reflector_columns",
]


def reflector_columns(refl: Reflectors) -> dict[str, NDArray[Any]]:
    """The ``truth/reflectors`` table (column -> array) of a scenario's reflectors,
    columns as :data:`gwcore.dataset_schema.REFLECTOR_COLUMNS`."""
    cols: dict[str, NDArray[Any]] = {
        "x0": refl.x0,
        "y0": refl.y0,
        "x1": refl.x1,
        "y1": refl.y1,
        "kind": np.array(refl.kind, dtype=str),
        "id": refl.id.astype(np.int32),
        "group": refl.group.astype(np.int32),
    }
    assert tuple(cols) == tuple(REFLECTOR_COLUMNS)
    return cols
