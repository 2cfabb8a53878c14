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

Everything is NumPy; the back ends wrap these functions in their own factors
(gtsam) or evaluate them for every particle at once (:func:`range_jacobians_many`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ogm.dataset import Dataset

from .errors import SlamInputError

__all__ = ["SensorGeometry", "predict_range", "range_jacobians", "range_jacobians_many"]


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


def _image(
    pose: NDArray[np.float64], line: NDArray[np.float64], geo: SensorGeometry,
    arrangement: int, direction: int,
) -> tuple[float, ...]:  # fmt: skip
    """One echo's geometry in scalars (this runs once per echo and solver iteration):
    ``u = g' - r`` (2), the receiver's offset from the generator ``x_r, y_r``, then
    ``cos psi, sin psi``, the generator's and receiver's sensor-frame offsets (2 + 2),
    the generator ``g`` (2), the wall normal ``n`` (2) and ``rho - n . g``."""
    psi = float(pose[2]) + float(geo.arrangement[arrangement])
    c, sn = math.cos(psi), math.sin(psi)
    gx0, gy0 = float(geo.generator[0]), float(geo.generator[1])
    orx = geo.first[0 if direction > 0 else 1]
    rx0, ry0 = float(orx[0]), float(orx[1])
    tx, ty = float(pose[0]), float(pose[1])
    gx, gy = tx + c * gx0 - sn * gy0, ty + sn * gx0 + c * gy0
    rx, ry = tx + c * rx0 - sn * ry0, ty + sn * rx0 + c * ry0
    nx, ny = math.cos(float(line[0])), math.sin(float(line[0]))
    off = float(line[1]) - (nx * gx + ny * gy)
    ux, uy = gx + 2.0 * off * nx - rx, gy + 2.0 * off * ny - ry
    return (ux, uy, rx0 - gx0, ry0 - gy0, c, sn, gx0, gy0, rx0, ry0, gx, gy, nx, ny, off)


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
    q = _image(pose, line, geo, arrangement, direction)
    s = q[0] * q[0] + q[1] * q[1] - q[3] * q[3]
    if s < 0:
        return math.nan
    return 0.5 * (direction * q[2] + math.sqrt(s))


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
    ux, uy, xr, yr, c, sn, gx0, gy0, rx0, ry0, gx, gy, nx, ny, off = _image(
        pose, line, geo, arrangement, direction
    )
    h = float(pose[2])
    length2 = ux * ux + uy * uy
    s = length2 - yr * yr
    if s <= 0 or length2 <= 0:
        raise SlamInputError("an echo's path is shorter than its receiver's offset")
    root = math.sqrt(s)
    z = 0.5 * (direction * xr + root)
    ax, ay = 0.5 * ux / root, 0.5 * uy / root  # dz/du
    nu = ax * nx + ay * ny
    # d/dt = -2 n n^T, then R(h) for a body-frame step
    wx, wy = -2.0 * nu * nx, -2.0 * nu * ny
    ch, sh = math.cos(h), math.sin(h)
    # d(R v)/dpsi = (-sin v_x - cos v_y, cos v_x - sin v_y); reflected for the generator
    dgx, dgy = -sn * gx0 - c * gy0, c * gx0 - sn * gy0
    drx, dry = -sn * rx0 - c * ry0, c * rx0 - sn * ry0
    ndg = nx * dgx + ny * dgy
    dpx, dpy = dgx - 2.0 * ndg * nx - drx, dgy - 2.0 * ndg * ny - dry
    px, py = -ny, nx  # n_perp
    npg = px * gx + py * gy
    dphx, dphy = 2.0 * off * px - 2.0 * npg * nx, 2.0 * off * py - 2.0 * npg * ny
    h_pose = np.array([[wx * ch + wy * sh, -wx * sh + wy * ch, ax * dpx + ay * dpy]])
    h_line = np.array([[ax * dphx + ay * dphy, 2.0 * nu]])
    return z, h_pose, h_line


def range_jacobians_many(
    poses: NDArray[np.float64], lines: NDArray[np.float64], geo: SensorGeometry,
    arrangement: int, direction: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """:func:`range_jacobians` for N pose-and-wall pairs at once (one echo, every
    particle of the particle filter): ``poses`` (N, 3) and ``lines`` (N, 2) give the
    predicted ranges (N,) m, nan where ``L < |y_r|``, their derivatives (N, 3) with
    respect to the pose in the *world* frame ``(x, y, h)``, and (N, 2) with respect to
    ``(phi, rho)``. The formulas are :func:`range_jacobians`' (tested equal), with the
    world-frame translation derivative ``-2 (dz/du . n) n`` not turned into the body
    frame."""
    q = np.asarray(poses, dtype=np.float64)
    ln = np.asarray(lines, dtype=np.float64)
    psi = q[:, 2] + float(geo.arrangement[arrangement])
    c, sn = np.cos(psi), np.sin(psi)
    gx0, gy0 = float(geo.generator[0]), float(geo.generator[1])
    orx = geo.first[0 if direction > 0 else 1]
    rx0, ry0 = float(orx[0]), float(orx[1])
    xr, yr = rx0 - gx0, ry0 - gy0
    gx, gy = q[:, 0] + c * gx0 - sn * gy0, q[:, 1] + sn * gx0 + c * gy0
    rx, ry = q[:, 0] + c * rx0 - sn * ry0, q[:, 1] + sn * rx0 + c * ry0
    nx, ny = np.cos(ln[:, 0]), np.sin(ln[:, 0])
    off = ln[:, 1] - (nx * gx + ny * gy)
    ux, uy = gx + 2.0 * off * nx - rx, gy + 2.0 * off * ny - ry
    s = ux * ux + uy * uy - yr * yr
    ok = s > 0
    root = np.sqrt(np.where(ok, s, 1.0))
    z = np.where(ok, 0.5 * (direction * xr + root), np.nan)
    ax, ay = 0.5 * ux / root, 0.5 * uy / root
    nu = ax * nx + ay * ny
    dgx, dgy = -sn * gx0 - c * gy0, c * gx0 - sn * gy0
    drx, dry = -sn * rx0 - c * ry0, c * rx0 - sn * ry0
    ndg = nx * dgx + ny * dgy
    dpx, dpy = dgx - 2.0 * ndg * nx - drx, dgy - 2.0 * ndg * ny - dry
    px, py = -ny, nx
    npg = px * gx + py * gy
    dphx, dphy = 2.0 * off * px - 2.0 * npg * nx, 2.0 * off * py - 2.0 * npg * ny
    h_pose = np.column_stack([-2.0 * nu * nx, -2.0 * nu * ny, ax * dpx + ay * dpy])
    h_line = np.column_stack([ax * dphx + ay * dphy, 2.0 * nu])
    return z, h_pose, h_line
