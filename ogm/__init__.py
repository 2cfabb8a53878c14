"""Guided-wave occupancy grid mapping: echoes, direction finding, log-odds maps.

``ogm`` reads any file in the dataset format (measured or simulated) and never imports
the simulator. Pipeline::

    ds = read_dataset("data.h5")
    params = MappingParams.from_dataset(ds)      # [mapping] table of scenario_toml, if any
    echoes = extract_echoes(ds, params)          # EchoTable
    ex = EchoExtractor(ds, params)               # the same, a block of poses at a time
    m = build_map(ds, params)                    # OccupancyMap
    write_map(m, "map.h5"); write_png(m, "map.png")
    write_ros_map(m, "map")                      # map.pgm + map.yaml

See ``docs/mapping.md``.
"""

from __future__ import annotations

from .dataset import Dataset, Truth, read_dataset, sha256_of
from .echoes import EchoExtractor, EchoTable, extract_echoes
from .errors import DatasetFormatError, MappingInputError
from .grid import FREE_P, OCCUPIED_P, GridSpec, classify, occupancy_masks, probability
from .mapfile import OccupancyMap, read_map, write_map
from .mapping import build_map, map_file
from .params import MappingParams
from .plots import write_png
from .rosmap import write_ros_map
from .sensor_model import inverse_sensor_model

__all__ = [
    "FREE_P",
    "OCCUPIED_P",
    "Dataset",
    "DatasetFormatError",
    "EchoExtractor",
    "EchoTable",
    "GridSpec",
    "MappingInputError",
    "MappingParams",
    "OccupancyMap",
    "Truth",
    "build_map",
    "classify",
    "extract_echoes",
    "inverse_sensor_model",
    "map_file",
    "occupancy_masks",
    "probability",
    "read_dataset",
    "read_map",
    "sha256_of",
    "write_map",
    "write_png",
    "write_ros_map",
]
