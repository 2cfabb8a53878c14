"""Every parameter of echo extraction and mapping, in one frozen object.

Units are SI (s, Hz, m, rad) except ``threshold_db`` (dB re the reference envelope peak).
``None`` means "take it from the dataset" (``beta``, ``group_velocity``, ``dead_zone``) or
"derive it" (``sigma`` = ``beta / 2``; ``min_separation`` = half the excitation length;
``extent`` from the believed poses and the echoes or walls, see :func:`ogm.mapping.grid_for`;
``two_sided`` from ``model``).
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import MappingInputError

if TYPE_CHECKING:
    from .dataset import Dataset

__all__ = [
    "MappingParams",
    "OCTOMAP_CLAMP_MIN",
    "OCTOMAP_CLAMP_MAX",
    "MAX_ECHOES_PER_DIRECTION",
    "MODELS",
    "check_parameter_types",
]

#: OctoMap's default clamping thresholds, p = 0.1192 and 0.971 (Hornung et al. 2013,
#: ``OcTreeBaseImpl`` defaults ``clamping_thres_min/max``), as log-odds: [-2.0, 3.5].
OCTOMAP_CLAMP_MIN = -2.0
OCTOMAP_CLAMP_MAX = 3.5

_NORMALISE = ("auto", "reference", "direct", "value")
#: The inverse sensor models of :func:`ogm.build_map` (docs/mapping.md).
MODELS = ("wall", "cone")
#: Largest ``echoes_per_direction``: the echo arrays hold this many ranges per cone
#: (the paper keeps up to two, section 3.2).
MAX_ECHOES_PER_DIRECTION = 64


def _fits(annotation: Any, value: Any) -> bool:
    """Whether ``value`` fits a field annotation (float: a finite real number)."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(annotation)
        return (value is None and type(None) in args) or any(
            _fits(a, value) for a in args if a is not type(None)
        )
    if annotation is bool:
        return isinstance(value, bool | np.bool_)
    if annotation is int:
        return isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)
    if annotation is float:
        real = isinstance(value, int | float | np.integer | np.floating)
        return real and not isinstance(value, bool | np.bool_) and math.isfinite(value)
    if annotation is str:
        return isinstance(value, str)
    if origin is tuple:
        return isinstance(value, tuple | list) and all(_fits(float, v) for v in value)
    return True


def check_parameter_types(values: dict[str, Any], where: str = "") -> None:
    """Refuse values that do not fit :class:`MappingParams`' field types (numbers must be
    finite), with one line naming the parameter; unknown names are ignored.

    Raises
    ------
    MappingInputError
    """
    hints = typing.get_type_hints(MappingParams)
    for f in dataclasses.fields(MappingParams):
        if f.name in values and not _fits(hints[f.name], values[f.name]):
            kind = str(hints[f.name]).replace("typing.", "")
            prefix = f"{where}: " if where else ""
            raise MappingInputError(
                f"{prefix}mapping parameter {f.name!r} = {values[f.name]!r}: must be {kind}"
                + (" and finite" if "float" in kind else "")
            )


@dataclass(frozen=True)
class MappingParams:
    """Parameters of :func:`ogm.extract_echoes` and :func:`ogm.build_map`.

    Attributes
    ----------
    band_low, band_high : float
        Band-pass corners, Hz (paper 3.1: 50-200 kHz). Zero-phase Butterworth.
    filter_order : int
        Butterworth order of each side (the band-pass has ``2 * filter_order`` poles).
    threshold_db : float
        Detection threshold on the normalised envelope, dB re the reference (-20 dB = 0.1).
    echoes_per_direction : int
        Echoes kept per direction and A-scan, nearest first (paper 3.2: up to two).
    normalise_to : {"auto", "reference", "direct", "value"}
        Envelope normalisation: the dataset's ``reference`` A-scan ("auto" uses it when
        present, else the direct signal), the direct signal of each A-scan, or
        ``reference_value``.
    reference_value : float or None
        Envelope peak (in processed-envelope units of ``ascan``) that maps to 0 dB, for
        ``normalise_to="value"``.
    resolve_overlaps : bool
        Test each detected peak for two merged echoes (a specular echo and a multipath
        arrival less than a burst later), by a least-squares fit of two copies of the
        dataset's ``reference`` echo, and time the echo by the first of the two (default
        True; needs a reference). See :mod:`ogm.matched`.
    pair_tolerance : float
        s, slack added to the largest possible inter-receiver delay ``|R1 - R2| / c``.
    min_separation : float or None
        s, smallest time between two peaks on one receiver; None = half the excitation.
    dead_zone : float or None
        s, peaks before this time are ignored; None = the dataset's ``dead_zone``.
    group_velocity : float or None
        m/s, ranging velocity; None = the dataset's ``group_velocity``.
    beta : float or None
        rad, half-angle of the cone; None = the dataset's ``beta``. Must be < pi/2.
    z_max : float
        m, largest range the sensor model trusts (paper 3.2: 3 m).
    no_echo_range : float or None
        m, how far a cone with no echo (below z_max) is marked free; None = z_max, the
        unshadowed rule of docs/mapping.md, section 2; 0 = such cones change nothing.
    shadowing : bool
        Reflector shadowing (default True): the free region of every cone stops, along
        each ray, at the first cell whose occupied evidence (the sum of all cones'
        occupied increments) is >= ``shadow_evidence``, less ``alpha / 2``; an SH wave
        does not pass a free edge, so a measurement says nothing behind one. False =
        the unshadowed rule of docs/mapping.md, section 2. See docs/mapping.md.
    shadow_evidence : float
        Occupied evidence (log-odds units, no prior, no clamping) that blocks free
        sweeps; default 1.7 = 2 * l_occ, two on-axis hits (see docs/mapping.md).
    alpha : float
        m, thickness of the occupied band. 5 mm = about +-1.5 sigma of the paper's 1.7 mm
        range accuracy (4.2), i.e. 5 cells at 1 mm.
    sigma : float or None
        rad, angular width of the occupied Gaussian; None = ``beta / 2`` (see docs).
    l_occ : float
        Log-odds of an occupied hit on the axis: 0.85 = log(0.7/0.3), OctoMap's
        ``prob_hit`` 0.7.
    l_free : float
        Largest log-odds decrement of a free cell: 0.4 ~ -log(0.4/0.6), OctoMap's
        ``prob_miss`` 0.4.
    p_prior : float
        Prior occupancy; the grid starts at ``l0 = log(p_prior / (1 - p_prior))``.
    clamp_min, clamp_max : float
        Log-odds clamping bounds (OctoMap defaults, p 0.1192 and 0.971).
    resolution : float
        m, cell size (paper 3.2: 1 mm).
    extent : tuple of 4 floats or None
        (x0, y0, x1, y1) m of the grid; None = automatic.
    margin : float
        m, margin added around an automatic extent.
    model : {"wall", "cone"}
        Inverse sensor model: "wall" (default), the specular-wall model of
        :mod:`ogm.wall_model`; "cone", the paper's Algorithm 2 (corrected, with
        shadowing), exactly as before the wall model, for comparison.
    two_sided : bool or None
        Read a peak that both receivers hear at the same time (within a quarter of the
        receivers' x spacing / c_g) as two echoes, one on each side at the same range
        (a single reflector in the beam gives at least ``spacing cos(beta) / c_g``);
        None = True for the wall model, False for the cone (its echoes as before).
    multiple_tolerance : float
        m, range tolerance of a predicted multiple (``ogm.echo_labels``), per bounce
        ``sqrt(n)``.
    wall_angle_step, wall_range_step : float
        rad, m: cells of the tangent-line accumulator (0.5 deg, 2 mm).
    wall_tolerance : float
        m, largest tangent residual of an echo on a wall (4 mm ~ 2.5 sigma of the
        paper's 1.7 mm range accuracy, section 4.2).
    wall_min_support : int
        Fewest echoes of a wall (or of a point reflector).
    wall_min_ratio : float
        Fewest echoes of a wall over the beams that should hear it (forward check).
    wall_opaque_amplitude : float
        Range-compensated amplitude (re the reference edge) above which a wall is
        opaque (a free edge: stops the beam); weaker ones (welds) pass it.
    wall_extension : float
        m, largest extension of an open wall end beyond its last specular point (the
        beam footprint, at most this).
    wall_corner_reach : float
        m, how far an open wall end is carried to meet another wall (a corner).
    wall_band : float
        m, width of a wall's occupied band in the grid.
    wall_forward_check : bool
        Remove opaque walls that the measured first echoes contradict (the forward
        model, :func:`ogm.wall_model.forward_refine`); default False: measured, it
        changes none of the built-in maps (docs/mapping.md 2b).
    """

    band_low: float = 50e3
    band_high: float = 200e3
    filter_order: int = 4
    threshold_db: float = -20.0
    echoes_per_direction: int = 2
    normalise_to: str = "auto"
    reference_value: float | None = None
    resolve_overlaps: bool = True
    pair_tolerance: float = 2e-6
    min_separation: float | None = None
    dead_zone: float | None = None
    group_velocity: float | None = None
    beta: float | None = None
    z_max: float = 3.0
    no_echo_range: float | None = None
    shadowing: bool = True
    shadow_evidence: float = 1.7
    alpha: float = 0.005
    sigma: float | None = None
    l_occ: float = 0.85
    l_free: float = 0.4
    p_prior: float = 0.5
    clamp_min: float = OCTOMAP_CLAMP_MIN
    clamp_max: float = OCTOMAP_CLAMP_MAX
    resolution: float = 0.001
    extent: tuple[float, float, float, float] | None = None
    margin: float = 0.05
    model: str = "wall"
    two_sided: bool | None = None
    multiple_tolerance: float = 0.005
    wall_angle_step: float = math.radians(0.5)
    wall_range_step: float = 0.002
    wall_tolerance: float = 0.004
    wall_min_support: int = 5
    wall_min_ratio: float = 0.5
    wall_opaque_amplitude: float = 0.3
    wall_extension: float = 0.05
    wall_corner_reach: float = 0.3
    wall_band: float = 0.003
    wall_forward_check: bool = False

    def __post_init__(self) -> None:
        def bad(name: str, why: str) -> MappingInputError:
            return MappingInputError(f"mapping parameter {name!r} = {getattr(self, name)!r}: {why}")

        check_parameter_types({f.name: getattr(self, f.name) for f in dataclasses.fields(self)})
        if not 0 < self.band_low < self.band_high:
            raise bad("band_low", f"need 0 < band_low < band_high ({self.band_high})")
        if self.filter_order < 1:
            raise bad("filter_order", "must be at least 1")
        if not 1 <= self.echoes_per_direction <= MAX_ECHOES_PER_DIRECTION:
            raise bad("echoes_per_direction", f"must be in [1, {MAX_ECHOES_PER_DIRECTION}]")
        if self.model not in MODELS:
            raise bad("model", f"must be one of {MODELS}")
        for name in ("multiple_tolerance", "wall_angle_step", "wall_range_step",
                     "wall_tolerance", "wall_extension", "wall_band"):  # fmt: skip
            if not getattr(self, name) > 0:
                raise bad(name, "must be positive")
        for name in ("wall_min_ratio", "wall_opaque_amplitude", "wall_corner_reach"):
            if getattr(self, name) < 0:
                raise bad(name, "must not be negative")
        if self.wall_min_support < 2:
            raise bad("wall_min_support", "must be at least 2")
        if self.normalise_to not in _NORMALISE:
            raise bad("normalise_to", f"must be one of {_NORMALISE}")
        if self.normalise_to == "value" and (self.reference_value or 0.0) <= 0.0:
            raise bad("reference_value", "normalise_to='value' needs a positive reference_value")
        if self.reference_value is not None and self.reference_value <= 0:
            raise bad("reference_value", "must be positive")
        for name in ("z_max", "alpha", "resolution", "l_occ", "l_free", "shadow_evidence"):
            if not getattr(self, name) > 0:
                raise bad(name, "must be positive")
        for name in ("pair_tolerance", "margin"):
            if getattr(self, name) < 0:
                raise bad(name, "must not be negative")
        for name in ("min_separation", "dead_zone", "no_echo_range"):
            v = getattr(self, name)
            if v is not None and v < 0:
                raise bad(name, "must not be negative")
        if self.group_velocity is not None and not self.group_velocity > 0:
            raise bad("group_velocity", "must be positive (m/s)")
        if self.beta is not None and not 0 < self.beta < math.pi / 2:
            raise bad("beta", "must be in (0, pi/2) rad")
        if self.sigma is not None and not self.sigma > 0:
            raise bad("sigma", "must be positive (rad)")
        if not 0 < self.p_prior < 1:
            raise bad("p_prior", "must be in (0, 1)")
        if not self.clamp_min < self.l0 < self.clamp_max:
            raise bad("clamp_min", f"need clamp_min < l0 ({self.l0:.3f}) < clamp_max")
        if self.extent is not None:
            x0, y0, x1, y1 = self.extent
            if not (x1 > x0 and y1 > y0):
                raise bad("extent", "need (x0, y0, x1, y1) with x1 > x0 and y1 > y0")

    @property
    def l0(self) -> float:
        """Prior log-odds, ``log(p_prior / (1 - p_prior))``."""
        return math.log(self.p_prior / (1.0 - self.p_prior))

    @property
    def threshold(self) -> float:
        """Detection threshold as an amplitude ratio, ``10 ** (threshold_db / 20)``."""
        return float(10.0 ** (self.threshold_db / 20.0))

    def resolved(self, ds: Dataset) -> MappingParams:
        """A copy with every ``None`` that the dataset can fill filled in."""
        beta = self.beta if self.beta is not None else float(ds.attrs["beta"])
        c = self.group_velocity if self.group_velocity is not None else ds.group_velocity
        dz = self.dead_zone if self.dead_zone is not None else float(ds.attrs.get("dead_zone", 0))
        sep = self.min_separation
        if sep is None:
            sep = 0.5 * ds.excitation.size / ds.sample_rate
        sigma = self.sigma if self.sigma is not None else beta / 2.0
        two = self.two_sided if self.two_sided is not None else self.model == "wall"
        try:
            return dataclasses.replace(
                self, beta=beta, group_velocity=c, dead_zone=dz, min_separation=sep,
                sigma=sigma, two_sided=two,
            )  # fmt: skip
        except MappingInputError as e:
            raise MappingInputError(f"{ds.path}: {e}") from None

    @classmethod
    def from_dataset(cls, ds: Dataset, **overrides: Any) -> MappingParams:
        """Defaults from the dataset's ``scenario_toml`` ``[mapping]`` table (keys
        ``echoes_per_direction``, ``threshold_db``, ``z_max``, ``resolution``) when present,
        then ``overrides`` (any field); ``None`` overrides are ignored."""
        kw: dict[str, Any] = {}
        table = ds.scenario_section("mapping")
        for key in ("echoes_per_direction", "threshold_db", "z_max", "resolution"):
            if key in table:
                kw[key] = table[key]
        names = {f.name for f in dataclasses.fields(cls)}
        for k, v in overrides.items():
            if k not in names:
                raise MappingInputError(f"unknown mapping parameter {k!r}")
            if v is not None:
                kw[k] = v
        return cls(**kw)

    def as_attrs(self) -> dict[str, Any]:
        """The parameters as HDF5-friendly attributes (``None`` -> absent)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out
