"""Realistic error sources of a simulated dataset: the scenario's ``[errors]`` table.

docs/errors.md describes each model, its parameters and sources. In short, the waves see
the *true* quantities and the dataset stores the *nominal* (believed) ones:

- odometry: the believed pose (dataset ``pose``, the scenario's path) drifts from the
  true pose (dataset ``truth/pose``, where the waves are excited) as a random walk per
  metre travelled plus a wheel-scale error; the drift is zero at the first pose;
- velocity: the true shear velocity differs from ``material.shear_velocity`` (which the
  dataset reports as ``group_velocity``) by a calibration error and a temperature offset;
- placement: the generator and receivers sit at fixed offsets from their nominal
  positions (one draw per dataset, as a built sensor head);
- coupling: every A-scan's amplitude varies (EMAT lift-off);
- coherent noise: a fixed in-band waveform is added to every A-scan.

Seeds. Per-dataset draws use ``SeedSequence(seed, spawn_key=(DATASET_STREAM, j))`` with
one ``j`` per source (:class:`Stream`), per-pose draws ``SeedSequence(seed,
spawn_key=(pose, 1))``; the white-noise stream of pose i, ``SeedSequence(seed,
spawn_key=(i,))``, is not touched, so a scenario whose errors are all 0 gives A-scans
bit-identical to one without the table. Each source always draws its standard normals,
whatever the sizes of the others, so switching one source on changes nothing else, and
scaling a size scales the same realisation.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace

import numpy as np
import shapely
from numpy.typing import NDArray

import scenarios
from scenarios import Errors, Scenario

from .errors import SimulationInputError

__all__ = [
    "DATASET_STREAM",
    "DCT_DT",
    "Stream",
    "Realisation",
    "active",
    "true_shear_velocity",
    "physical_scenario",
    "odometry_drift",
    "slip_losses",
    "placement_offsets",
    "coherent_waveform",
    "coupling_gains",
    "realise",
]

#: First spawn-key word of the per-dataset streams: far above any pose index, so they
#: never coincide with a per-pose stream ``(pose,)`` or ``(pose, 1)``.
DATASET_STREAM = 2**31 - 1
#: Second spawn-key word of the per-pose error stream (after the pose index).
POSE_STREAM = 1

#: Temperature coefficient of the shear velocity of structural steel, m/s per K.
#: Stated value -0.35 m/s/K (-1.1e-4 per K at 3200 m/s): ultrasonic velocities in steel
#: fall with temperature; the Olympus 38DL PLUS manual (DMTA-10004-01EN rev. D, 10.7)
#: gives -1.8e-4 per K ("about 1 % per 55 C") for the (longitudinal) gauging velocity of
#: most steels, and the relative coefficient of the shear velocity is smaller, about
#: 1e-4 per K, i.e. 0.3-0.4 m/s per K. The value is an assumption within that range.
DCT_DT = -0.35


class Stream(enum.IntEnum):
    """Second spawn-key word of each per-dataset stream."""

    ODOMETRY = 0
    PLACEMENT = 1
    COHERENT = 2
    SLIP = 3


def _dataset_rng(seed: int, stream: Stream) -> np.random.Generator:
    return np.random.default_rng(
        np.random.SeedSequence(seed, spawn_key=(DATASET_STREAM, int(stream)))
    )


def active(e: Errors) -> bool:
    """True when any error source is switched on."""
    return any(getattr(e, k) != 0 for k in Errors.__dataclass_fields__)


def true_shear_velocity(s: Scenario) -> float:
    """The shear velocity the waves travel at, m/s.

    ``c_true = c_nom (1 + velocity_error) + DCT_DT * temperature_offset``.
    """
    e = s.errors
    c = s.material.shear_velocity
    return float(c * (1.0 + e.velocity_error) + DCT_DT * e.temperature_offset)


def physical_scenario(s: Scenario) -> Scenario:
    """``s`` with its true shear velocity (``s`` itself when there is no velocity error)."""
    if s.errors.velocity_error == 0 and s.errors.temperature_offset == 0:
        return s
    return replace(s, material=replace(s.material, shear_velocity=true_shear_velocity(s)))


def slip_losses(d: NDArray[np.float64], e: Errors, *, seed: int) -> NDArray[np.float64] | None:
    """Distance lost to wheel slip in each step, m (len(d),), or None without slip.

    Slip events form a Poisson process in the reported distance: a step of length ``d``
    slips with probability ``1 - exp(-odometry_slip_rate d)``; a slip loses an
    exponential distance of mean ``odometry_slip_length``, at most the step (the wheels
    turned; the robot stood still at worst). Drawn from the stream
    :attr:`Stream.SLIP`, one uniform and one exponential per step whatever the sizes.
    """
    if e.odometry_slip_rate == 0 or e.odometry_slip_length == 0:
        return None
    d = np.asarray(d, dtype=np.float64)
    rng = _dataset_rng(seed, Stream.SLIP)
    u = rng.random(d.size)
    lost = rng.standard_exponential(d.size) * e.odometry_slip_length
    slips = u < -np.expm1(-e.odometry_slip_rate * d)
    return np.where(slips, np.minimum(lost, d), 0.0)


def odometry_drift(
    poses: NDArray[np.float64], e: Errors, *, seed: int
) -> NDArray[np.float64] | None:
    """True poses of a robot whose odometry reports ``poses``, or None without drift.

    Between believed poses i-1 and i the odometry reports the world displacement
    ``db`` (length ``d``). The heading error ``eh`` random-walks,
    ``eh_i = eh_{i-1} + sh sqrt(d) n_i``; the true displacement is ``db`` turned by the
    heading error at the start of the step, shortened by the step's slip loss ``u_i``
    (:func:`slip_losses`; 0 without slip) and shrunk by the wheel scale,
    ``R(eh_{i-1}) db (1 - u_i / d) / (1 + s)``, plus a translation random walk
    ``st sqrt(d) (m_i, l_i)``. True heading = believed heading + ``eh_i``. Everything
    is zero at pose 0.

    Parameters
    ----------
    poses : (P, 3) float, believed x m, y m, heading rad
    e : Errors (``odometry_translation`` m/sqrt(m), ``odometry_heading_deg`` deg/sqrt(m),
        ``odometry_scale``, ``odometry_slip_rate`` 1/m, ``odometry_slip_length`` m)
    seed : int

    Returns
    -------
    (P, 3) float or None
    """
    st, sh = e.odometry_translation, np.deg2rad(e.odometry_heading_deg)
    slip_on = e.odometry_slip_rate != 0 and e.odometry_slip_length != 0
    if st == 0 and sh == 0 and e.odometry_scale == 0 and not slip_on:
        return None
    poses = np.asarray(poses, dtype=np.float64)
    n = _dataset_rng(seed, Stream.ODOMETRY).standard_normal((len(poses), 3))
    db = np.diff(poses[:, :2], axis=0)
    d = np.hypot(db[:, 0], db[:, 1])
    root = np.sqrt(d)
    eh = np.concatenate([[0.0], np.cumsum(sh * root * n[1:, 2])])
    c, sn = np.cos(eh[:-1]), np.sin(eh[:-1])
    turned = np.column_stack([c * db[:, 0] - sn * db[:, 1], sn * db[:, 0] + c * db[:, 1]])
    lost = slip_losses(d, e, seed=seed)
    if lost is not None:  # without slip the steps keep their bits
        kept = np.where(d > 0, 1.0 - lost / np.where(d > 0, d, 1.0), 1.0)
        turned = turned * kept[:, None]
    step = turned / (1.0 + e.odometry_scale) + st * root[:, None] * n[1:, :2]
    true = np.empty_like(poses)
    true[0, :2] = poses[0, :2]
    true[1:, :2] = poses[0, :2] + np.cumsum(step, axis=0)
    true[:, 2] = poses[:, 2] + eh
    return true


def placement_offsets(
    generator: NDArray[np.float64], receivers: NDArray[np.float64], e: Errors, *, seed: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """True generator (2,) and receiver (R, 2) offsets in the sensor frame, m.

    Nominal + N(0, placement_tolerance^2) per coordinate, one draw per dataset.
    """
    g = np.asarray(generator, dtype=np.float64)
    r = np.asarray(receivers, dtype=np.float64)
    if e.placement_tolerance == 0:
        return g, r
    n = _dataset_rng(seed, Stream.PLACEMENT).standard_normal((1 + len(r), 2))
    n *= e.placement_tolerance
    return g + n[0], r + n[1:]


def coherent_waveform(
    e: Errors, excitation: NDArray[np.float64], n_time: int, *, seed: int
) -> NDArray[np.float64] | None:
    """The coherent-noise waveform (n_time,), reference units, or None when off.

    White Gaussian noise filtered by the excitation burst (so its spectrum is the
    transducer band's, and matched filtering does not remove it), scaled to an RMS of
    ``10^(coherent_noise_db / 20)`` over the record: stationary, and the same in every
    A-scan of the dataset.
    """
    if e.coherent_noise_db == 0:
        return None
    ex = np.asarray(excitation, dtype=np.float64)
    w = _dataset_rng(seed, Stream.COHERENT).standard_normal(n_time + len(ex) - 1)
    y = np.convolve(w, ex, mode="valid")[:n_time]
    return y * (10.0 ** (e.coherent_noise_db / 20.0) / np.sqrt(np.mean(y**2)))


def coupling_gains(
    e: Errors, *, seed: int, pose: int, shape: tuple[int, int]
) -> NDArray[np.float64] | None:
    """Linear amplitude factors (arrangement, receiver) of one pose, or None when off.

    Gain in dB = generator share (one per arrangement) + receiver share, each
    N(0, coupling_db^2 / 2), so that one A-scan's gain has a std of ``coupling_db``.
    Drawn from the per-pose stream ``SeedSequence(seed, spawn_key=(pose, 1))``.
    """
    if e.coupling_db == 0:
        return None
    A, R = shape
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(pose, POSE_STREAM)))
    n = rng.standard_normal((A, 1 + R))
    db = e.coupling_db / np.sqrt(2.0) * (n[:, :1] + n[:, 1:])
    return np.asarray(10.0 ** (db / 20.0))


@dataclass(frozen=True)
class Realisation:
    """The error realisation of one scenario and seed.

    Attributes
    ----------
    seed : int
    true_poses : (P, 3) float or None (no odometry error)
    generator : (2,) float, true generator offset, m, sensor frame
    receivers : (R, 2) float, true receiver offsets, m
    coherent : (n_time,) float or None
    """

    seed: int
    true_poses: NDArray[np.float64] | None
    generator: NDArray[np.float64]
    receivers: NDArray[np.float64]
    coherent: NDArray[np.float64] | None


def _check_on_plate(s: Scenario, real: Realisation, poses: NDArray[np.float64]) -> None:
    """The true sensor positions must stay on the plate, as validation checks the nominal
    ones; a drift or placement error that pushes one off is reported, not simulated."""
    true = real.true_poses if real.true_poses is not None else poses
    arr = np.deg2rad(np.asarray(s.robot.arrangements_deg, dtype=float))
    inner = scenarios.plate_polygon(s.plate).buffer(-scenarios.EDGE_CLEARANCE)
    for name, off in [("generator", real.generator), *(("receiver", r) for r in real.receivers)]:
        pos = scenarios.sensor_positions(true, arr, tuple(off)).reshape(-1, 2)
        inside = shapely.contains_xy(inner, pos[:, 0], pos[:, 1])
        if not inside.all():
            k = int(np.argmin(inside))
            ip = k // len(arr)
            x, y = pos[k]
            raise SimulationInputError(
                f"{s.source or s.id}: with [errors] and seed {real.seed} the true {name} "
                f"position at pose {ip} is ({x:.3f}, {y:.3f}) m, off the plate or inside a "
                "hole; use smaller odometry/placement errors or keep the path further "
                "from the edges"
            )


def realise(
    s: Scenario,
    *,
    seed: int,
    poses: NDArray[np.float64],
    excitation: NDArray[np.float64],
    n_time: int,
) -> Realisation:
    """Draw the per-dataset errors of scenario ``s`` for ``seed``.

    Parameters
    ----------
    s : Scenario
    seed : int
    poses : (P, 3) float, believed poses (``scenarios.robot_poses``)
    excitation : (n,) float, the sampled burst (shape of the coherent noise)
    n_time : int, samples per A-scan

    Raises
    ------
    SimulationInputError
        A true sensor position falls off the plate.
    """
    e = s.errors
    gen, rx = placement_offsets(
        np.asarray(s.transducer.generator), np.asarray(s.transducer.receivers), e, seed=seed
    )
    real = Realisation(
        seed=seed,
        true_poses=odometry_drift(poses, e, seed=seed),
        generator=gen,
        receivers=rx,
        coherent=coherent_waveform(e, excitation, n_time, seed=seed),
    )
    if real.true_poses is not None or e.placement_tolerance != 0:
        _check_on_plate(s, real, poses)
    return real
