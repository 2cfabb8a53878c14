"""Physical validation of a parsed scenario (docs/design.md, "Scenario files", issue 2 item 3).

Each check raises :class:`~scenarios.errors.ScenarioError` naming the key; soft problems
emit :class:`~scenarios.errors.ScenarioWarning`.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.validation import explain_validity

from gwcore.dataset_schema import MAX_SAMPLES

from . import _model as m
from .errors import ScenarioError, ScenarioWarning
from .poses import robot_poses, sensor_positions

__all__ = ["validate", "MODE_RE", "ID_RE"]

ID_RE = re.compile(r"^[a-z0-9][a-z0-9-]*-v[0-9]+$")
MODE_RE = re.compile(r"^SH([0-9]|[1-9][0-9])$")
#: Sensors closer than this to a boundary count as off the plate (m); an EMAT centre on
#: the very edge is not a placement a crawler can make.
EDGE_CLEARANCE = 1e-4
#: Largest coordinate magnitude accepted, m: no plate is larger than 10 km, and beyond
#: this the geometry predicates lose their precision.
MAX_COORD = 1e4
#: Most measurement poses a scenario may ask for (path length / step).
MAX_POSES = 1_000_000
#: Most samples per A-scan (sample_rate x duration): the dataset format's own bound,
#: gwcore.dataset_schema.MAX_SAMPLES (MAX_SAMPLES is imported from there above).


def _positive(src: str, key: str, v: float, *, allow_zero: bool = False) -> None:
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        need = "zero or positive" if allow_zero else "positive"
        raise ScenarioError(src, key, f"must be {need} and finite, got {v!r}")


def _check_points(src: str, key: str, pts: m.Ring) -> None:
    for i, (x, y) in enumerate(pts):
        if abs(x) > MAX_COORD or abs(y) > MAX_COORD:
            raise ScenarioError(
                src, f"{key}[{i}]", f"({x:g}, {y:g}) is beyond {MAX_COORD:g} m; use metres"
            )


def _check_ring(src: str, key: str, ring: m.Ring) -> Polygon:
    if len(ring) < 3:
        raise ScenarioError(src, key, f"a polygon needs at least 3 points, got {len(ring)}")
    _check_points(src, key, ring)
    for i in range(len(ring)):
        if ring[i] == ring[(i + 1) % len(ring)]:
            j = (i + 1) % len(ring)
            what = "the last point repeats the first (rings are closed implicitly; drop it)"
            raise ScenarioError(
                src, key, what if j == 0 else f"points {i} and {j} coincide (zero-length edge)"
            )
    poly = Polygon(ring)
    if not poly.is_valid:
        raise ScenarioError(src, key, f"invalid polygon: {explain_validity(poly)}")
    if poly.area <= 0:
        raise ScenarioError(src, key, "polygon has zero area")
    return poly


def validate(s: m.Scenario) -> m.Scenario:
    """Raise :class:`ScenarioError` on the first invalid value; return ``s`` unchanged."""
    src = s.source
    if not ID_RE.match(s.id):
        raise ScenarioError(src, "id", f"must look like 'name-vN' (lower case), got {s.id!r}")
    mat = s.material
    _positive(src, "material.shear_velocity", mat.shear_velocity)
    _positive(src, "material.density", mat.density)
    _positive(src, "material.attenuation_db", mat.attenuation_db, allow_zero=True)
    if not (0.0 <= mat.poisson_ratio < 0.5):
        raise ScenarioError(
            src, "material.poisson_ratio", f"must be in [0, 0.5), got {mat.poisson_ratio}"
        )

    plate = s.plate
    _positive(src, "plate.thickness", plate.thickness)
    outer = _check_ring(src, "plate.outline", plate.outline)
    holes: list[Polygon] = []
    for i, h in enumerate(plate.holes):
        hp = _check_ring(src, f"plate.holes[{i}]", h)
        if not outer.contains(hp) or outer.exterior.intersects(hp.exterior):
            raise ScenarioError(src, f"plate.holes[{i}]", "hole is not strictly inside the outline")
        for j, other in enumerate(holes):
            if hp.intersects(other):
                raise ScenarioError(
                    src, f"plate.holes[{i}]", f"hole overlaps or touches plate.holes[{j}]"
                )
        holes.append(hp)
    if len(set(plate.cut_edges)) != len(plate.cut_edges):
        raise ScenarioError(src, "plate.cut_edges", "an edge index is listed twice")
    for i in plate.cut_edges:
        if not 0 <= i < len(plate.outline):
            raise ScenarioError(
                src,
                "plate.cut_edges",
                f"edge index {i} is not an outline edge (0..{len(plate.outline) - 1})",
            )
    poly = shapely.geometry.polygon.orient(Polygon(plate.outline, list(plate.holes)), sign=1.0)
    if not poly.is_valid:  # belt and braces: the checks above should catch every case
        raise ScenarioError(src, "plate", f"invalid plate polygon: {explain_validity(poly)}")

    for i, w in enumerate(s.welds):
        key = f"weld[{i}]"
        if len(w.path) < 2:
            raise ScenarioError(src, f"{key}.path", "a weld path needs at least 2 points")
        _check_points(src, f"{key}.path", w.path)
        line = LineString(w.path)
        if line.length <= 0:
            raise ScenarioError(src, f"{key}.path", "weld path has zero length")
        if not poly.buffer(1e-9).covers(line):
            raise ScenarioError(src, f"{key}.path", "weld does not lie inside the plate")
        _positive(src, f"{key}.width", w.width)
        _positive(src, f"{key}.cap_height", w.cap_height, allow_zero=True)
        _positive(src, f"{key}.root_height", w.root_height, allow_zero=True)
        _check_weld_bead(src, key, w)

    t = s.transducer
    _positive(src, "transducer.wavelength", t.wavelength)
    if t.periods < 1:
        raise ScenarioError(src, "transducer.periods", f"must be at least 1, got {t.periods}")
    _positive(src, "transducer.aperture", t.aperture)
    if len(t.receivers) < 1:
        raise ScenarioError(src, "transducer.receivers", "at least one receiver is needed")
    for name, off in [
        ("transducer.generator", t.generator),
        *((f"transducer.receivers[{i}]", rx) for i, rx in enumerate(t.receivers)),
    ]:
        if math.hypot(*off) > 1.0:
            raise ScenarioError(src, name, f"{off} is more than 1 m from the sensor-frame origin")
    _positive(src, "transducer.q_factor", t.q_factor, allow_zero=True)
    _positive(src, "transducer.tuned_frequency", t.tuned_frequency, allow_zero=True)
    if t.q_factor > 0 and t.tuned_frequency == 0:
        raise ScenarioError(
            src, "transducer.tuned_frequency", "must be set (Hz) when transducer.q_factor > 0"
        )

    e = s.excitation
    _positive(src, "excitation.frequency", e.frequency)
    if e.cycles < 1:
        raise ScenarioError(src, "excitation.cycles", f"must be at least 1, got {e.cycles}")
    if e.window not in ("hann", "rect"):
        raise ScenarioError(src, "excitation.window", f"must be 'hann' or 'rect', got {e.window!r}")

    a = s.acquisition
    _positive(src, "acquisition.sample_rate", a.sample_rate)
    _positive(src, "acquisition.duration", a.duration)
    _positive(src, "acquisition.dead_zone", a.dead_zone, allow_zero=True)
    if a.dead_zone >= a.duration:
        raise ScenarioError(
            src, "acquisition.dead_zone", "must be shorter than acquisition.duration"
        )
    if not 0 <= a.bits <= 32:
        raise ScenarioError(src, "acquisition.bits", f"must be 0 (ideal) or 1..32, got {a.bits}")
    if not a.modes:
        raise ScenarioError(src, "acquisition.modes", "at least one mode is needed")
    for mode in a.modes:
        if not MODE_RE.match(mode):
            raise ScenarioError(
                src, "acquisition.modes", f"unknown mode {mode!r}; use SH0, SH1, SH2 ..."
            )
    if len(set(a.modes)) != len(a.modes):
        raise ScenarioError(src, "acquisition.modes", "a mode is listed twice")
    if not 0 <= a.max_order <= 20:
        raise ScenarioError(src, "acquisition.max_order", f"must be 0..20, got {a.max_order}")
    n_samples = a.sample_rate * a.duration
    if n_samples > MAX_SAMPLES:
        raise ScenarioError(
            src,
            "acquisition.duration",
            f"sample_rate x duration = {n_samples:.3g} samples per A-scan; at most "
            f"{MAX_SAMPLES:.0e}",
        )
    # Highest frequency of interest: the first spectral null above the centre of the
    # burst, f (1 + 2/N) for a Hann window and f (1 + 1/N) for a rectangular one.
    f_hi = e.frequency * (1 + (2.0 if e.window == "hann" else 1.0) / e.cycles)
    if a.sample_rate < 2 * f_hi:
        raise ScenarioError(
            src,
            "acquisition.sample_rate",
            f"{a.sample_rate:g} Hz is below twice the highest frequency of interest ({f_hi:g} Hz)",
        )

    if not math.isfinite(s.noise.snr_db):
        raise ScenarioError(src, "noise.snr_db", "must be finite")

    r = s.robot
    _positive(src, "robot.step", r.step)
    if not r.path:
        raise ScenarioError(src, "robot.path", "at least one waypoint is needed")
    _check_points(src, "robot.path", r.path)
    length = LineString(r.path).length if len(r.path) > 1 else 0.0
    if length / r.step > MAX_POSES:
        raise ScenarioError(
            src,
            "robot.step",
            f"path length {length:g} m / step {r.step:g} m gives more than {MAX_POSES} poses",
        )
    if not r.arrangements_deg:
        raise ScenarioError(src, "robot.arrangements_deg", "at least one arrangement is needed")
    if isinstance(r.heading_deg, str) and r.heading_deg != "along-path":
        raise ScenarioError(
            src, "robot.heading_deg", f"must be degrees or 'along-path', got {r.heading_deg!r}"
        )

    mp = s.mapping
    if mp.echoes_per_direction < 1:
        raise ScenarioError(src, "mapping.echoes_per_direction", "must be at least 1")
    _positive(src, "mapping.z_max", mp.z_max)
    _positive(src, "mapping.resolution", mp.resolution)

    _check_errors(src, s.errors)
    _check_sensors(s, poly)
    _soft_checks(s, poly)
    return s


#: Weld bead profiles (docs/scenarios.md, "[[weld]]").
WELD_PROFILES = ("parabolic", "trapezoid")


def _check_weld_bead(src: str, key: str, w: m.Weld) -> None:
    """Profile, toe angle and the weld-metal / heat-affected-zone properties of a weld."""
    if w.profile not in WELD_PROFILES:
        raise ScenarioError(
            src, f"{key}.profile", f"must be 'parabolic' or 'trapezoid', got {w.profile!r}"
        )
    if w.profile == "trapezoid":
        if w.toe_angle_deg is None:
            raise ScenarioError(src, f"{key}.toe_angle_deg", "required with profile 'trapezoid'")
        a = w.toe_angle_deg
        if not 0.0 < a <= 90.0:
            raise ScenarioError(src, f"{key}.toe_angle_deg", f"must be in (0, 90], got {a:g}")
        run = 1.0 / math.tan(math.radians(a)) if a < 90.0 else 0.0
        for part, height, foot in (
            ("cap", w.cap_height, w.width),
            ("root", w.root_height, w.width / 2),
        ):
            if 2.0 * height * run > foot * (1.0 + 1e-12):
                raise ScenarioError(
                    src,
                    f"{key}.toe_angle_deg",
                    f"{a:g} deg is too shallow for the {part}: its flanks "
                    f"({height * run * 1e3:.3g} mm each) do not fit in its foot width "
                    f"({foot * 1e3:.3g} mm)",
                )
    elif w.toe_angle_deg is not None:
        raise ScenarioError(
            src, f"{key}.toe_angle_deg", "only with profile 'trapezoid' (the parabola has none)"
        )
    for name in ("metal_shear_velocity", "metal_density", "haz_shear_velocity"):
        v = getattr(w, name)
        if v is not None:
            _positive(src, f"{key}.{name}", v)
    _positive(src, f"{key}.haz_width", w.haz_width, allow_zero=True)
    if w.haz_shear_velocity is not None and w.haz_width == 0.0:
        raise ScenarioError(
            src, f"{key}.haz_shear_velocity", "needs haz_width > 0 (no heat-affected zone)"
        )


#: Bounds of the [errors] keys: beyond them the model stops being a small perturbation
#: (a 20 % velocity error or a 100 K offset is a wrong material, not a calibration error).
ERRORS_LIMITS = {
    "velocity_error": 0.2,
    "temperature_offset": 100.0,
    "odometry_scale": 0.2,
    "odometry_slip_rate": 100.0,
    "odometry_slip_length": 0.1,
    "placement_tolerance": 0.01,
    "coupling_db": 20.0,
}


def _check_errors(src: str, e: m.Errors) -> None:
    for key in (
        "odometry_translation", "odometry_heading_deg", "odometry_slip_rate",
        "odometry_slip_length", "placement_tolerance",
    ):  # fmt: skip
        _positive(src, f"errors.{key}", getattr(e, key), allow_zero=True)
    _positive(src, "errors.coupling_db", e.coupling_db, allow_zero=True)
    for key, limit in ERRORS_LIMITS.items():
        v = getattr(e, key)
        if abs(v) > limit:
            raise ScenarioError(src, f"errors.{key}", f"must be within +-{limit:g}, got {v:g}")
    if e.coherent_noise_db > 0:
        raise ScenarioError(
            src,
            "errors.coherent_noise_db",
            f"must be negative (dB below the reference echo) or 0 = off, "
            f"got {e.coherent_noise_db:g}",
        )


def _check_sensors(s: m.Scenario, poly: Polygon) -> None:
    poses = robot_poses(s.robot)
    arr = np.deg2rad(np.asarray(s.robot.arrangements_deg))
    inner = poly.buffer(-EDGE_CLEARANCE)
    names = [("transducer.generator", s.transducer.generator)] + [
        (f"transducer.receivers[{i}]", rx) for i, rx in enumerate(s.transducer.receivers)
    ]
    for name, off in names:
        pos = sensor_positions(poses, arr, off).reshape(-1, 2)
        inside = shapely.contains_xy(inner, pos[:, 0], pos[:, 1])
        if not inside.all():
            k = int(np.argmin(inside))
            ip, ia = divmod(k, len(arr))
            x, y = pos[k]
            raise ScenarioError(
                s.source,
                "robot.path",
                f"{name} at pose {ip}, arrangement {s.robot.arrangements_deg[ia]:g} deg is at "
                f"({x:.3f}, {y:.3f}) m, off the plate or inside a hole",
            )


def _soft_checks(s: m.Scenario, poly: Polygon) -> None:
    # Phase matching: mode n at wavenumber 2 pi / lambda_P has
    # f = c_T / (2 pi) * sqrt(k^2 + (n pi / d)^2)  (docs/physics.md, sections 1-2).
    n = int(s.acquisition.modes[0][2:])
    k = 2 * np.pi / s.transducer.wavelength
    f_match = s.material.shear_velocity / (2 * np.pi) * math.hypot(k, n * np.pi / s.plate.thickness)
    f = s.excitation.frequency
    if abs(f - f_match) > 0.15 * f_match:
        warnings.warn(
            f"{s.source}: excitation.frequency {f:g} Hz is far from {f_match:.0f} Hz, where "
            f"the {s.transducer.wavelength * 1e3:g} mm PPM period phase-matches "
            f"{s.acquisition.modes[0]}",
            ScenarioWarning,
            stacklevel=3,
        )
    poses = robot_poses(s.robot)
    pts = shapely.points(poses[:, 0], poses[:, 1])
    dmin = float(np.min(shapely.distance(poly.boundary, pts)))
    round_trip = 2 * dmin / s.material.shear_velocity
    if s.acquisition.duration < round_trip:
        warnings.warn(
            f"{s.source}: acquisition.duration {s.acquisition.duration:g} s is shorter than the "
            f"round trip to the nearest edge ({round_trip:.3g} s)",
            ScenarioWarning,
            stacklevel=3,
        )
