"""The measurement and motion models of guided-wave SLAM (docs/slam.md, "Model").

Landmarks are walls, lines ``n(phi) . x = rho`` with ``n = (cos phi, sin phi)``
pointing from the robot towards the wall (:class:`ogm.wall_model.Wall`). An echo of
arrangement ``a`` at pose ``(x, y, h)`` travels from the generator ``g`` to the wall and
back to the receiver that hears it first ``r`` (R1 forward, R2 backward; both at their
sensor-frame offsets turned by ``psi = h + a``). Its path length is that of the image
source, ``L = |g' - r|`` with ``g' = g + 2 (rho - n . g) n``, and ogm reports it as the
range ``z = (d x_r + sqrt(L^2 - y_r^2)) / 2`` (``d`` = +1 forward, -1 backward;
``(x_r, y_r)`` the receiver's offset from the generator; docs/mapping.md, section 1,
:func:`ogm.echoes._range`). :func:`predict_range` is that forward model, exact for a
straight wall at any obliquity: off the normal the range is not the perpendicular
distance (by about ``-y_r sin(delta) / 2``, 3.5 mm at 10 deg for ``y_r`` = 40 mm), and
this is also how the heading enters the ranges.

Pose increments follow gtsam's ``Pose2`` retraction to first order: a body-frame
translation ``R(h) (dx, dy)`` and a heading change ``dh``.

Everything is NumPy; the back ends wrap these functions in their own factors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ogm.dataset import Dataset

from .errors import SlamInputError

__all__ = ["SensorGeometry", "predict_range", "range_jacobians"]


@dataclass(frozen=True)
class SensorGeometry:
    """The sensor head as the dataset gives it (nominal offsets, sensor frame, m).

    Attributes
    ----------
    arrangement : (A,) float, rad, relative to the heading
    generator : (2,) float, m
    first : (2, 2) float, m: row 0 the offset of R1 (heard first by forward echoes),
        row 1 that of R2 (backward echoes), both from the sensor-frame origin
    """

    arrangement: NDArray[np.float64]
    generator: NDArray[np.float64]
    first: NDArray[np.float64]

    @classmethod
    def from_dataset(cls, ds: Dataset) -> SensorGeometry:
        """From an ``ogm.Dataset`` (``arrangement``, ``generator_offset``,
        ``receiver_offset``); R1 is the receiver of larger sensor-frame x, as
        :func:`ogm.echoes.extract_echoes` takes it."""
        rx = np.asarray(ds.receiver_offset, dtype=np.float64)
        if rx.shape != (2, 2) or rx[0, 0] == rx[1, 0]:
            raise SlamInputError(
                "SLAM needs exactly two receivers at different sensor-frame x, "
                f"got receiver_offset {rx.tolist()}"
            )
        order = [0, 1] if rx[0, 0] > rx[1, 0] else [1, 0]
        return cls(
            arrangement=np.asarray(ds.arrangement, dtype=np.float64),
            generator=np.asarray(ds.generator_offset, dtype=np.float64),
            first=rx[order],
        )


def _rot(a: float) -> NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


_J = np.array([[0.0, -1.0], [1.0, 0.0]])  # d R(a) / da = R(a) J


_Parts = tuple[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float, float]


def _parts(
    pose: NDArray[np.float64], line: NDArray[np.float64], geo: SensorGeometry,
    arrangement: int, direction: int,
) -> _Parts:  # fmt: skip
    """(L, u = g' - r, g, n, x_r, y_r) of one echo."""
    psi = float(pose[2]) + float(geo.arrangement[arrangement])
    rot = _rot(psi)
    t = np.asarray(pose[:2], dtype=np.float64)
    og = geo.generator
    orx = geo.first[0 if direction > 0 else 1]
    g = t + rot @ og
    r = t + rot @ orx
    n = np.array([math.cos(line[0]), math.sin(line[0])])
    img = g + 2.0 * (float(line[1]) - float(n @ g)) * n
    u = img - r
    rel = orx - og
    return float(np.hypot(u[0], u[1])), u, g, n, float(rel[0]), float(rel[1])


def predict_range(
    pose: NDArray[np.float64], line: NDArray[np.float64], geo: SensorGeometry,
    arrangement: int, direction: int,
) -> float:  # fmt: skip
    """The range (m) ogm would report for an echo of the wall ``line = (phi rad, rho m)``
    heard at ``pose = (x m, y m, h rad)`` by ``arrangement`` (index) in ``direction``
    (+1 forward, -1 backward); nan when ``L < |y_r|``.

    Examples
    --------
    A wall 1 m ahead, met head-on (the receivers' offset from the axis shortens the
    path's view of it by ``sqrt(L^2 - y_r^2)``, exactly as ogm undoes):

    >>> geo = SensorGeometry(np.zeros(1), np.zeros(2), np.array([[0.025, 0.04], [-0.025, 0.04]]))
    >>> round(predict_range(np.zeros(3), np.array([0.0, 1.0]), geo, 0, 1), 12)
    1.0
    """
    length, _, _, _, xr, yr = _parts(pose, line, geo, arrangement, direction)
    s = length * length - yr * yr
    if s < 0:
        return math.nan
    return 0.5 * (direction * xr + math.sqrt(s))


def range_jacobians(
    pose: NDArray[np.float64], line: NDArray[np.float64], geo: SensorGeometry,
    arrangement: int, direction: int,
) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """The predicted range (m) and its derivatives: (1, 3) with respect to a pose
    increment ``(dx, dy, dh)`` in the body frame (gtsam's ``Pose2`` tangent), and
    (1, 2) with respect to ``(phi, rho)``.

    ``g' - r = (I - 2 n n^T) g + 2 rho n - r``, so ``d/dt = -2 n n^T`` (then
    ``R(h)`` for a body-frame step), ``d/dpsi = (I - 2 n n^T) R' o_g - R' o_r``,
    ``d/drho = 2 n`` and ``d/dphi = 2 (rho - n . g) n_perp - 2 (n_perp . g) n``.
    """
    length, u, g, n, xr, yr = _parts(pose, line, geo, arrangement, direction)
    s = length * length - yr * yr
    if s <= 0 or length <= 0:
        raise SlamInputError("an echo's path is shorter than its receiver's offset")
    root = math.sqrt(s)
    z = 0.5 * (direction * xr + root)
    dz_du = (0.5 / root) * u  # dz/dL * dL/du = (L / 2 root) (u / L)
    h = float(pose[2])
    psi = h + float(geo.arrangement[arrangement])
    rot = _rot(psi)
    reflect = np.eye(2) - 2.0 * np.outer(n, n)
    orx = geo.first[0 if direction > 0 else 1]
    d_t = reflect - np.eye(2)  # g and r both move with t
    d_psi = reflect @ (rot @ _J @ geo.generator) - rot @ _J @ orx
    n_perp = np.array([-n[1], n[0]])
    d_phi = 2.0 * (float(line[1]) - float(n @ g)) * n_perp - 2.0 * float(n_perp @ g) * n
    d_rho = 2.0 * n
    h_pose = np.empty((1, 3))
    h_pose[0, :2] = dz_du @ d_t @ _rot(h)
    h_pose[0, 2] = float(dz_du @ d_psi)
    h_line = np.array([[float(dz_du @ d_phi), float(dz_du @ d_rho)]])
    return z, h_pose, h_line
