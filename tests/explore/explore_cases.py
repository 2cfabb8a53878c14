"""Small plates for the exploration tests (short records, coarse grids: fast)."""

from __future__ import annotations

from typing import Any

import scenarios
from scenarios import Scenario

#: A plate 0.6 x 0.4 m with a pocket 0.3 x 0.15 m above it, joined by a neck 6 cm wide:
#: narrower than the robot's footprint (2 x 5.7 cm), so the pocket cannot be entered.
POCKET_OUTLINE = [
    [0.0, 0.0], [0.6, 0.0], [0.6, 0.4], [0.33, 0.4], [0.33, 0.5], [0.45, 0.5],
    [0.45, 0.65], [0.15, 0.65], [0.15, 0.5], [0.27, 0.5], [0.27, 0.4], [0.0, 0.4],
]  # fmt: skip
POCKET = (0.15, 0.5, 0.45, 0.65)  # x0, y0, x1, y1 of the pocket, m


def small(extra: dict[str, Any] | None = None) -> Scenario:
    """The FEA plate's sensor on a plain 0.6 x 0.4 m plate: 0.5 ms records at 4 MHz,
    first-order paths, a 4 mm map."""
    o: dict[str, Any] = {
        "plate.outline": [[0.0, 0.0], [0.6, 0.0], [0.6, 0.4], [0.0, 0.4]],
        "plate.holes": [],
        "plate.cut_edges": [],
        "acquisition.duration": 0.5e-3,
        "acquisition.sample_rate": 4e6,
        "acquisition.max_order": 1,
        "robot.path": [[0.15, 0.15], [0.35, 0.15], [0.35, 0.25]],
        "robot.step": 0.05,
        "mapping.resolution": 0.004,
        "mapping.z_max": 0.8,
    }
    o.update(extra or {})
    return scenarios.load("paper-fea-plate-v1", o)


def pocket() -> Scenario:
    """The pocket plate (:data:`POCKET_OUTLINE`)."""
    return small({"plate.outline": POCKET_OUTLINE, "robot.path": [[0.15, 0.15], [0.2, 0.15]]})


#: A plate 0.9 x 0.6 m crossed by a butt weld at x = 0.45 m (the paper lab plate's weld:
#: 20 mm wide, 2 mm cap, 1 mm root): the robot must drive over the weld, which echoes,
#: and never touch an edge.
WELDED_OUTLINE = [[0.0, 0.0], [0.9, 0.0], [0.9, 0.6], [0.0, 0.6]]
WELD_X = 0.45


def welded() -> Scenario:
    """The welded plate (:data:`WELDED_OUTLINE`), starting 0.2 m from two edges."""
    weld = {"path": [[WELD_X, 0.0], [WELD_X, 0.6]], "width": 0.020, "cap_height": 0.002,
            "root_height": 0.001}  # fmt: skip
    return small({"plate.outline": WELDED_OUTLINE, "weld": [weld],
                  "robot.path": [[0.2, 0.2], [0.25, 0.2]]})  # fmt: skip
