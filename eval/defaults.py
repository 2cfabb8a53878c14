"""Every default threshold and tolerance of the evaluator, with the reason for its value.

One frozen object, :data:`DEFAULTS`, holds them (as trimesh keeps its ``tol``); functions
take them as keyword arguments whose defaults come from here, so a study or a user can
change one without touching global state. Distances are in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

from ogm.grid import FREE_P, OCCUPIED_P

__all__ = ["EvalDefaults", "DEFAULTS", "PAPER_SIGMA_MM"]

#: The paper's experimental range accuracy, 1 sigma, mm (section 4.2, Fig. 14b).
PAPER_SIGMA_MM = 1.7


@dataclass(frozen=True)
class EvalDefaults:
    """Defaults of range matching and map scoring.

    Attributes
    ----------
    occupied_p, free_p : float
        A cell is occupied when its probability is at least ``occupied_p``, free when it
        is at most ``free_p``: :data:`ogm.grid.OCCUPIED_P` and :data:`ogm.grid.FREE_P`,
        the thresholds of the map's PNG and ROS map.
    map_tolerance : float
        m. An occupied cell within this distance of a true reflector is correct, and a
        boundary sample with an occupied cell within it is recalled. 5 mm is about three
        times the paper's 1.7 mm range accuracy (1 sigma), i.e. it admits >99 % of
        correctly ranged echoes, while still being only 5 cells at the paper's 1 mm grid,
        far below the ~10 cm feature sizes (hole, cut) the map has to resolve.
    range_gate : float
        m. An echo is matched to a true reflector only if its range is within this of the
        reflector's true perpendicular distance; otherwise it is an outlier. 20 mm is
        ~12 sigma of the paper's accuracy, so no genuinely ranged echo is rejected, yet
        well below the ~50 mm range extent of the 4-cycle tone burst (4 x 25 mm / 2), so
        an echo from a different path (a corner, a diffraction or a second-order
        reflection) is rarely taken for a specular one.
    histogram_bins : int
        Bins of the coarse error histogram: 7, as the paper's Fig. 14b.
    fine_bin : float
        m. Bin width of the fine error histogram: 1 mm, the grid cell of the paper.
    z_max : float
        m. Range within which a reflector counts toward the miss rate when the map does
        not record its own ``z_max`` (paper 3.2: 3 m for the miniaturised EMATs).
    echoes_per_direction : int
        Nearest visible reflectors per beam direction that count toward the miss rate,
        when the map does not record its own (paper 3.2: up to two echoes per direction).
    """

    occupied_p: float = OCCUPIED_P
    free_p: float = FREE_P
    map_tolerance: float = 0.005
    range_gate: float = 0.020
    histogram_bins: int = 7
    fine_bin: float = 0.001
    z_max: float = 3.0
    echoes_per_direction: int = 2


DEFAULTS = EvalDefaults()
