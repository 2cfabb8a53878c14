"""A ROS ``map_server`` map (PGM + YAML) for nav2, classified by :func:`ogm.grid.classify`.

Grid row 0 is the bottom row; the PGM's first row is the top row, as map_server expects,
so the writer flips the rows. The YAML's thresholds are :data:`ogm.grid.OCCUPIED_P` and
:data:`ogm.grid.FREE_P`, the ones the cells were classified with.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from .grid import FREE_P, OCCUPIED_P, classify

if TYPE_CHECKING:
    from .mapfile import OccupancyMap

__all__ = ["PGM_FREE", "PGM_OCCUPIED", "PGM_UNKNOWN", "write_ros_map"]

#: map_server trinary pixel values
PGM_OCCUPIED, PGM_FREE, PGM_UNKNOWN = 0, 254, 205


def write_ros_map(m: OccupancyMap, prefix: str | os.PathLike[str]) -> tuple[str, str]:
    """Write ``PREFIX.pgm`` (binary P5, trinary) and ``PREFIX.yaml``; returns both paths.

    YAML keys: image, resolution, origin [x, y, 0], negate 0, occupied_thresh 0.65,
    free_thresh 0.25, mode trinary. ``origin`` is the lower-left corner of the map, as
    map_server defines it.
    """
    prefix = os.fspath(prefix)
    pgm, yaml = prefix + ".pgm", prefix + ".yaml"
    cls = classify(m.log_odds)
    pix = np.full(cls.shape, PGM_UNKNOWN, dtype=np.uint8)
    pix[cls == 0] = PGM_FREE
    pix[cls == 1] = PGM_OCCUPIED
    top_first = pix[::-1]  # row 0 of the PGM is the top of the map
    ny, nx = int(top_first.shape[0]), int(top_first.shape[1])
    with open(pgm, "wb") as fh:
        fh.write(f"P5\n# gwogm map\n{nx} {ny}\n255\n".encode("ascii"))
        fh.write(np.ascontiguousarray(top_first).tobytes())
    x0, y0 = m.grid.origin
    text = (
        f"image: {os.path.basename(pgm)}\n"
        "mode: trinary\n"
        f"resolution: {m.grid.resolution!r}\n"
        f"origin: [{x0!r}, {y0!r}, 0.0]\n"
        "negate: 0\n"
        f"occupied_thresh: {OCCUPIED_P}\n"
        f"free_thresh: {FREE_P}\n"
    )
    with open(yaml, "w", encoding="utf-8") as fh:
        fh.write(text)
    return pgm, yaml
