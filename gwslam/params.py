"""SLAM parameters with their units, defaults and the reasons for them (docs/slam.md).

The defaults describe a magnetic-wheel crawler and the paper's ranging; they are what
the estimator assumes, not what a simulated dataset was made with (the SLAM step never
reads a scenario's ``[errors]`` or ``truth``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import SlamInputError

__all__ = ["SlamParams", "BACKENDS", "NOISE"]

#: The estimation back ends, by the name ``gwogm slam --backend`` takes.
BACKENDS = ("gtsam", "pf")
#: How the noise levels are set (``SlamParams.noise``, ``gwogm slam --noise``).
NOISE = ("estimated", "fixed")


@dataclass(frozen=True)
class SlamParams:
    """What the estimator assumes about the odometry and the ranges.

    Attributes
    ----------
    odometry_translation : float
        m per sqrt(m) of travel: std of each body-frame coordinate of one step's
        displacement, ``odometry_translation sqrt(d)``. Default 0.002 (lateral creep of
        magnetic wheels, docs/errors.md).
    odometry_scale : float
        Std of the prior of the wheel-scale error, dimensionless: one unknown of the
        whole run (the odometry reports ``1 + s`` times the distance), estimated with
        the poses. Default 0.02 (the 1-2 % usually quoted for wheel odometry, the upper
        end).
    heading_rate_deg : float
        deg per m, std of the prior of a constant heading-rate bias of the odometry (one
        unknown of the run: unequal wheel radii turn a skid-steered crawler at a constant
        rate per metre, Borenstein's systematic error), estimated with the poses.
        Default 2.0.
    odometry_heading_deg : float
        deg per sqrt(m): std of one step's heading change, ``odometry_heading_deg
        sqrt(d)``. Default 1.0 (a skid-steered crawler's encoder heading).
    odometry_floor : float
        m (and rad) added in quadrature to every step's std, so a zero-length step
        still has a finite information. Default 1e-4.
    range_sigma : float
        m, std of one echo's range about the wall's. Default 0.002 (the paper's 1.7 mm,
        section 4.2, rounded up for the sensor head's placement errors).
    robust_k : float
        Huber threshold of the range and odometry factors, in stds: an echo or a step
        off by more counts linearly (a multiple the labels missed, a wheel slip).
        Default 2.0.
    wall_prior_angle_deg, wall_prior_range : float
        deg and m, std of the weak prior that holds each wall near the line the wall
        mapper fitted (a wall seen from one place only would otherwise be free to turn).
        Defaults 10 and 0.1.
    start_sigma : float
        m and rad, std of the prior on the first pose, which defines the map frame (the
        robot starts where it is placed; odometry drift is zero there). Default 1e-4.
    tolerances : tuple of float
        m, the wall mapper's ``wall_tolerance`` in each outer iteration (association
        from coarse to fine: a drifted wall's echoes spread more than the final
        tolerance). The last one is also the final map's tolerance when it equals the
        mapping parameter; the map itself always uses the mapping parameters.
        Default (0.064, 0.032, 0.016, 0.008, 0.004, 0.004): the first is wider than
        a few slips of a centimetre and the drift of a lab run.
    converged : float
        m, stop the outer iterations early when no pose moved more than this in one.
        Default 1e-4.
    max_iterations : int
        Levenberg-Marquardt iterations per solve. Default 100.
    noise : str
        ``"estimated"`` (default): the odometry's random walks and the range std above
        are only the starting values; from the first outer iteration whose tolerance is
        at most ``noise_from_tolerance`` on, each solve's variance components
        (:mod:`gwslam.variance`: a group's squared whitened residuals over its
        redundancy) rescale them, and ``noise_rounds`` more solves follow the last
        association. Three groups: the odometry's translation rows, its heading rows
        (``odometry_components="separate"``; or both as one group with their ratio
        kept, ``"joint"``) and the ranges (``estimate_range_sigma``). ``"fixed"``: the
        values above are used as they are, not estimated.
    odometry_components : str
        ``"separate"`` (default) or ``"joint"``, see ``noise``.
    estimate_range_sigma : bool
        Estimate ``range_sigma`` too (default True).
    noise_from_tolerance : float
        m, see ``noise``. Default 0.008 (before, the association is still coarse and a
        wrongly associated echo would be taken for noise).
    noise_rounds : int
        Solves after the last association, each with the variances of the one before
        (stopped early when every factor is within 2 % of 1). Default 4.
    translation_bounds : (float, float)
        m per sqrt(m), floor and ceiling of the estimated ``odometry_translation``.
        Default (1e-5, 0.05).
    heading_bounds_deg : (float, float)
        deg per sqrt(m), floor and ceiling of the estimated ``odometry_heading_deg``.
        Default (0.01, 10.0).
    range_sigma_bounds : (float, float)
        m, floor and ceiling of the estimated ``range_sigma``. Default (2e-4, 0.02):
        a tenth of a wavelength's 1/100 up to a centimetre.
    pf_particles : int
        Particles of the ``pf`` back end (:mod:`gwslam.pf_backend`). Default 1000.
    pf_slip_rate : float
        Wheel slips per metre the ``pf`` back end's motion model allows for (a step of
        length ``d`` slips with probability ``1 - exp(-pf_slip_rate d)``); the ``gtsam``
        back end's Huber kernel does this job there. Default 1.0: a slip a metre, more
        often than a crawler on clean steel slips (docs/errors.md), so that a slip is
        never a surprise to the filter.
    pf_slip_sigma : float
        m, std of a slip's extra translation along the step in the ``pf`` motion model.
        Default 0.02: slips of a centimetre or two (docs/errors.md).
    pf_seed : int
        Seed of the ``pf`` back end's random draws (same data and seed, same result).
        Default 0.
    """

    odometry_translation: float = 0.002
    odometry_scale: float = 0.02
    heading_rate_deg: float = 2.0
    odometry_heading_deg: float = 1.0
    odometry_floor: float = 1e-4
    range_sigma: float = 0.002
    robust_k: float = 2.0
    wall_prior_angle_deg: float = 10.0
    wall_prior_range: float = 0.1
    start_sigma: float = 1e-4
    tolerances: tuple[float, ...] = (0.064, 0.032, 0.016, 0.008, 0.004, 0.004)
    converged: float = 1e-4
    max_iterations: int = 100
    noise: str = "estimated"
    odometry_components: str = "separate"
    estimate_range_sigma: bool = True
    noise_from_tolerance: float = 0.008
    noise_rounds: int = 4
    translation_bounds: tuple[float, float] = (1e-5, 0.05)
    heading_bounds_deg: tuple[float, float] = (0.01, 10.0)
    range_sigma_bounds: tuple[float, float] = (2e-4, 0.02)
    pf_particles: int = 1000
    pf_slip_rate: float = 1.0
    pf_slip_sigma: float = 0.02
    pf_seed: int = 0

    def __post_init__(self) -> None:
        for name in (
            "odometry_translation", "odometry_scale", "heading_rate_deg", "odometry_heading_deg",
            "odometry_floor", "range_sigma", "robust_k", "wall_prior_angle_deg",
            "wall_prior_range", "start_sigma", "converged",
        ):  # fmt: skip
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise SlamInputError(f"SLAM parameter {name!r} = {v!r}: must be a finite number")
            if v <= 0 and name not in ("odometry_translation", "odometry_scale"):
                raise SlamInputError(f"SLAM parameter {name!r} = {v!r}: must be > 0")
            if v < 0:
                raise SlamInputError(f"SLAM parameter {name!r} = {v!r}: must be >= 0")
        if not self.tolerances or not all(
            isinstance(t, int | float) and math.isfinite(t) and t > 0 for t in self.tolerances
        ):
            raise SlamInputError(
                f"SLAM parameter 'tolerances' = {self.tolerances!r}: must be one or more "
                "positive lengths (m)"
            )
        if isinstance(self.max_iterations, bool) or not isinstance(self.max_iterations, int):
            raise SlamInputError("SLAM parameter 'max_iterations' must be an int")
        if self.max_iterations < 1:
            raise SlamInputError("SLAM parameter 'max_iterations' must be at least 1")
        if self.noise not in NOISE:
            raise SlamInputError(
                f"SLAM parameter 'noise' = {self.noise!r}: must be one of {', '.join(NOISE)}"
            )
        if self.odometry_components not in ("joint", "separate"):
            raise SlamInputError(
                f"SLAM parameter 'odometry_components' = {self.odometry_components!r}: "
                "must be 'joint' or 'separate'"
            )
        if not isinstance(self.estimate_range_sigma, bool):
            raise SlamInputError("SLAM parameter 'estimate_range_sigma' must be a bool")
        if (
            isinstance(self.noise_rounds, bool)
            or not isinstance(self.noise_rounds, int)
            or (self.noise_rounds < 0)
        ):
            raise SlamInputError("SLAM parameter 'noise_rounds' must be an int >= 0")
        if not (math.isfinite(self.noise_from_tolerance) and self.noise_from_tolerance > 0):
            raise SlamInputError("SLAM parameter 'noise_from_tolerance' must be > 0 (m)")
        for name, low in (("pf_particles", 2), ("pf_seed", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise SlamInputError(f"SLAM parameter {name!r} = {v!r}: must be an int >= {low}")
        for name in ("pf_slip_rate", "pf_slip_sigma"):
            v = getattr(self, name)
            if (
                isinstance(v, bool)
                or not isinstance(v, int | float)
                or not (math.isfinite(v) and v >= 0)
            ):
                raise SlamInputError(f"SLAM parameter {name!r} = {v!r}: must be a number >= 0")
        for name in ("translation_bounds", "heading_bounds_deg", "range_sigma_bounds"):
            lo_hi = getattr(self, name)
            if not (
                isinstance(lo_hi, tuple) and len(lo_hi) == 2
                and all(isinstance(v, int | float) and math.isfinite(v) for v in lo_hi)
                and 0 < lo_hi[0] <= lo_hi[1]
            ):  # fmt: skip
                raise SlamInputError(
                    f"SLAM parameter {name!r} = {lo_hi!r}: must be (floor, ceiling) "
                    "with 0 < floor <= ceiling"
                )
