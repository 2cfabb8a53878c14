"""Frozen dataclasses for the tables of a scenario file (docs/design.md, "Scenario files").

All quantities are SI (m, s, Hz, m/s, kg/m^3); angles are stored in degrees and levels
in dB exactly as in the file, in fields whose names end in ``_deg`` and ``_db``.
Points are tuples ``(x, y)`` in metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = [
    "Point",
    "Material",
    "Plate",
    "Weld",
    "Transducer",
    "Excitation",
    "Acquisition",
    "Noise",
    "Robot",
    "Mapping",
    "Errors",
    "Scenario",
]

Point = tuple[float, float]
Ring = tuple[Point, ...]


@dataclass(frozen=True)
class Material:
    """Plate material.

    Attributes
    ----------
    shear_velocity : float
        Bulk shear velocity c_T = SH0 group velocity, m/s (paper section 3.1: 3200 m/s).
    poisson_ratio : float
        Poisson's ratio nu, dimensionless (mild steel ~0.29).
    density : float
        Density rho, kg/m^3.
    attenuation_db : float
        Amplitude attenuation along the path, dB per metre.
    """

    shear_velocity: float = 3200.0
    poisson_ratio: float = 0.29
    density: float = 7850.0
    attenuation_db: float = 0.5


@dataclass(frozen=True)
class Plate:
    """Plate geometry.

    Attributes
    ----------
    thickness : float
        Plate thickness d, m.
    outline : tuple of (x, y)
        Outer boundary, m, counter-clockwise or clockwise (normalised on use), not closed
        (the last point is not repeated).
    holes : tuple of rings
        Interior holes, m.
    cut_edges : tuple of int
        Indices i of outline edges (outline[i] -> outline[i+1]) that are machined cuts,
        reported with kind ``"cut"`` in the ground truth instead of ``"outer"``.
    outline_file : str or None
        Where the outline was read from (provenance only; the resolved outline is inline,
        so two scenarios with the same geometry compare equal).
    """

    thickness: float = 0.010
    outline: Ring = ()
    holes: tuple[Ring, ...] = ()
    cut_edges: tuple[int, ...] = ()
    outline_file: str | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Weld:
    """A butt weld: an internal line with a thickness profile.

    Attributes
    ----------
    path : tuple of (x, y)
        Weld centre line, m (polyline, two or more points).
    width : float
        Weld cap width across the centre line, m.
    cap_height : float
        Reinforcement above the plate surface, m.
    root_height : float
        Root protrusion below the plate, m.
    profile : str
        Shape of cap and root across the weld: ``"parabolic"`` (cap parabolic over the
        width, root parabolic over half of it) or ``"trapezoid"`` (flat top, flanks at
        ``toe_angle_deg`` to the plate surface, feet at the same widths).
    toe_angle_deg : float or None
        Flank angle of the trapezoid profile, degrees from the plate surface (0 < angle
        <= 90); only with ``profile = "trapezoid"``, which needs it.
    metal_shear_velocity : float or None
        Shear velocity of the weld metal, m/s; None: that of the plate.
    metal_density : float or None
        Density of the weld metal, kg/m^3; None: that of the plate.
    haz_width : float
        Width of the heat-affected zone on each side of the weld, m (0: none).
    haz_shear_velocity : float or None
        Shear velocity of the heat-affected zone, m/s; None: that of the plate.
    """

    path: Ring
    width: float = 0.020
    cap_height: float = 0.002
    root_height: float = 0.001
    profile: str = "parabolic"
    toe_angle_deg: float | None = None
    metal_shear_velocity: float | None = None
    metal_density: float | None = None
    haz_width: float = 0.0
    haz_shear_velocity: float | None = None


@dataclass(frozen=True)
class Transducer:
    """PPM EMAT design, shared by generator and receivers.

    Attributes
    ----------
    wavelength : float
        Magnet period lambda_P, m (paper: 25 mm commercial, 22 mm miniaturised).
    periods : int
        Number of magnet periods P along the wave axis (2P line forces).
    aperture : float
        Active width across the wave axis, m.
    generator : (x, y)
        Generator centre in the sensor frame, m.
    receivers : tuple of (x, y)
        Receiver centres in the sensor frame, m (R1, R2).
    q_factor : float
        Quality factor of the tuned coil networks of transmitter and receiver
        (:mod:`gwsim.tuning`); 0 (default) is an untuned, flat response.
    tuned_frequency : float
        Resonance frequency of those networks, Hz (needed when ``q_factor > 0``).
    """

    wavelength: float = 0.025
    periods: int = 6
    aperture: float = 0.030
    generator: Point = (0.0, 0.0)
    receivers: tuple[Point, ...] = ((0.025, 0.04), (-0.025, 0.04))
    q_factor: float = 0.0
    tuned_frequency: float = 0.0


@dataclass(frozen=True)
class Excitation:
    """Tone burst. ``frequency`` in Hz, ``cycles`` count, ``window`` "hann" or "rect"."""

    frequency: float = 128e3
    cycles: int = 4
    window: str = "hann"


@dataclass(frozen=True)
class Acquisition:
    """Digitiser and simulation window.

    Attributes
    ----------
    sample_rate : float
        Hz.
    duration : float
        Record length from excitation start, s.
    dead_zone : float
        Receiver blanked and saturated before this time, s (0 = none).
    bits : int
        Digitiser resolution in bits; 0 = ideal (no quantisation).
    modes : tuple of str
        Guided modes to synthesise, "SH0", "SH1", ...
    max_order : int
        Maximum number of specular reflections per path.
    """

    sample_rate: float = 10e6
    duration: float = 2.0e-3
    dead_zone: float = 0.0
    bits: int = 0
    modes: tuple[str, ...] = ("SH0",)
    max_order: int = 3


@dataclass(frozen=True)
class Noise:
    """White noise level: SNR in dB at the reference echo (docs/design.md, "Amplitude unit")."""

    snr_db: float = 40.0


@dataclass(frozen=True)
class Robot:
    """Measurement poses.

    Attributes
    ----------
    arrangements_deg : tuple of float
        EMAT-set directions relative to the robot heading, degrees.
    heading_deg : float or "along-path"
        Fixed heading in degrees, or the direction of travel.
    step : float
        Distance between measurement poses along the path, m.
    path : tuple of (x, y)
        Waypoints, m; resampled at ``step``. One waypoint is one pose.
    """

    path: Ring
    arrangements_deg: tuple[float, ...] = (0.0, 45.0, 90.0)
    heading_deg: float | str = 0.0
    step: float = 0.01


@dataclass(frozen=True)
class Mapping:
    """Mapping defaults a scenario suggests to ``ogm`` (extension of the contract).

    Attributes
    ----------
    echoes_per_direction : int
        Echoes kept per direction (paper 3.2: up to two; section 4.2 evaluated one).
    threshold_db : float
        Detection threshold relative to the reference echo, dB.
    z_max : float
        Maximum range of the inverse sensor model, m (paper 3.2: 3 m).
    resolution : float
        Grid cell size, m (paper 3.2: 1 mm).
    """

    echoes_per_direction: int = 2
    threshold_db: float = -20.0
    z_max: float = 3.0
    resolution: float = 0.001


@dataclass(frozen=True)
class Errors:
    """Realistic error sources (docs/errors.md); every one is off (0) by default.

    Random quantities are seeded: per-dataset draws come from
    ``SeedSequence(seed, spawn_key=(2**31 - 1, j))``, per-pose draws from
    ``SeedSequence(seed, spawn_key=(pose, 1))``; the white-noise stream
    ``SeedSequence(seed, spawn_key=(pose,))`` is never touched, so a scenario with every
    error off gives the same A-scans as one without the table. The physics uses the
    true values; the dataset stores the nominal (believed) ones.

    Attributes
    ----------
    odometry_translation : float
        Random walk of the position error, m per sqrt(m) of travel (std of each world
        coordinate after 1 m of travel). Zero at the first pose.
    odometry_heading_deg : float
        Random walk of the heading error, degrees per sqrt(m) of travel.
    odometry_scale : float
        Systematic wheel-scale error, dimensionless: odometry reports (1 + s) times the
        distance truly travelled.
    odometry_slip_rate : float
        Wheel-slip events per metre of reported travel (a Poisson process: a step of
        length d slips with probability ``1 - exp(-rate d)``).
    odometry_slip_length : float
        Mean distance lost in one slip event, m (exponential; at most the step): the
        wheels turn, the robot does not move as far.
    velocity_error : float
        Fractional calibration error of the shear velocity: the true c_T is
        ``material.shear_velocity * (1 + velocity_error)`` while the dataset reports the
        nominal group velocity.
    temperature_offset : float
        Plate temperature minus the temperature at which ``material.shear_velocity`` was
        calibrated, K; changes the true c_T by ``gwsim.errors_model.DCT_DT`` per K.
    placement_tolerance : float
        Standard deviation of each coordinate of the generator and receiver offsets from
        their nominal positions, m; drawn once per dataset (a built sensor head).
    coupling_db : float
        Standard deviation of the per-A-scan amplitude, dB (EMAT lift-off; the generator's
        and the receiver's share are drawn apart, half the variance each).
    coherent_noise_db : float
        RMS level, dB re the reference echo peak, of a fixed in-band waveform (pick-up,
        sensor-head reverberation) added identically to every A-scan; must be negative,
        0 = off.
    """

    odometry_translation: float = 0.0
    odometry_heading_deg: float = 0.0
    odometry_scale: float = 0.0
    # added after version 1 of the resolved TOML: written only when set, so that the
    # resolved text (and the datasets' scenario_toml) of older scenarios stays the same
    odometry_slip_rate: float = field(default=0.0, metadata={"omit_default": True})
    odometry_slip_length: float = field(default=0.0, metadata={"omit_default": True})
    velocity_error: float = 0.0
    temperature_offset: float = 0.0
    placement_tolerance: float = 0.0
    coupling_db: float = 0.0
    coherent_noise_db: float = 0.0


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario.

    Attributes
    ----------
    id : str
        ``name-vN``; a new meaning gets a new version, never an edit in place.
    """

    id: str
    plate: Plate
    robot: Robot
    title: str = ""
    description: str = ""
    material: Material = Material()
    welds: tuple[Weld, ...] = ()
    transducer: Transducer = Transducer()
    excitation: Excitation = Excitation()
    acquisition: Acquisition = Acquisition()
    noise: Noise = Noise()
    mapping: Mapping = Mapping()
    errors: Errors = Errors()
    source: str = field(default="", compare=False)
