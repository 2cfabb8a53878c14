"""The map file as ogm sees it: an :class:`OccupancyMap` (grid, echo table, parameters).

The format itself (layout, validation, atomic writing) belongs to the floor,
:mod:`gwcore.map_file`; this module converts between its arrays and ogm's objects, and
checks the recorded mapping parameters against :class:`ogm.MappingParams`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from gwcore.map_file import (
    MAP_FORMAT,
    MAP_FORMAT_VERSION,
    MapContent,
    SlamContent,
    read_map_content,
    write_map_content,
)

from .echoes import EchoTable
from .errors import MapFormatError, MappingInputError
from .grid import GridSpec, probability
from .params import check_parameter_types
from .walls import Walls

__all__ = ["OccupancyMap", "write_map", "read_map", "MAP_FORMAT", "MAP_FORMAT_VERSION"]


@dataclass(frozen=True)
class OccupancyMap:
    """A log-odds occupancy grid with what made it.

    Attributes
    ----------
    log_odds : (ny, nx) float32
    grid : GridSpec
    echoes : EchoTable
    params : dict
        The resolved mapping parameters (plus ``cell_updates``).
    source_dataset : str
        Path of the dataset.
    source_sha256 : str
        SHA-256 of the dataset file.
    walls : Walls or None
        Wall segments fitted to the occupied cells (:mod:`ogm.walls`); None for a map
        file written without them.
    slam_pose : (P, 3) float or None
        The corrected poses the map was built from (``gwogm slam``, docs/slam.md); None
        for a map built from the dataset's poses.
    slam_sigma : (P, 3) float or None
        Their marginal stds (x m, y m, heading rad).
    slam_backend : str
        The SLAM back end's name ("" without SLAM).
    """

    log_odds: np.ndarray
    grid: GridSpec
    echoes: EchoTable
    params: dict[str, Any]
    source_dataset: str
    source_sha256: str
    walls: Walls | None = None
    slam_pose: np.ndarray | None = None
    slam_sigma: np.ndarray | None = None
    slam_backend: str = ""

    @property
    def probability(self) -> np.ndarray:
        """(ny, nx) float64 occupancy probability."""
        return probability(self.log_odds)


def write_map(m: OccupancyMap, path: str | os.PathLike[str]) -> None:
    """Write a map file atomically (temporary file in the same folder, then rename)."""
    write_map_content(
        MapContent(
            log_odds=m.log_odds,
            origin=m.grid.origin,
            resolution=m.grid.resolution,
            echoes=m.echoes.columns(),
            params=m.params,
            source_dataset=m.source_dataset,
            source_sha256=m.source_sha256,
            walls=None if m.walls is None else m.walls.columns(),
            slam=None
            if m.slam_pose is None
            else SlamContent(pose=m.slam_pose, sigma=m.slam_sigma, backend=m.slam_backend),
        ),
        path,
    )


def read_map(path: str | os.PathLike[str]) -> OccupancyMap:
    """Read and validate a map file (:func:`gwcore.map_file.read_map_content`, then the
    recorded mapping parameters' types).

    Raises
    ------
    FileNotFoundError, MapFormatError (a DatasetFormatError), one line naming the field.
    """
    p = os.fspath(path)
    c = read_map_content(p)
    try:
        check_parameter_types(c.params, p)
    except MappingInputError as e:
        raise MapFormatError(str(e)) from None
    updates = c.params.get("cell_updates", 0)
    if isinstance(updates, bool) or not isinstance(updates, int):
        raise MapFormatError(f"{p}: parameter 'cell_updates' = {updates!r}: must be an int")
    return OccupancyMap(
        log_odds=c.log_odds,
        grid=GridSpec(c.origin, c.resolution, c.log_odds.shape),
        echoes=EchoTable.from_columns(c.echoes),
        params=c.params,
        source_dataset=c.source_dataset,
        source_sha256=c.source_sha256,
        walls=None if c.walls is None else Walls.from_columns(c.walls),
        slam_pose=None if c.slam is None else c.slam.pose,
        slam_sigma=None if c.slam is None else c.slam.sigma,
        slam_backend="" if c.slam is None else c.slam.backend,
    )
