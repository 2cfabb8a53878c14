"""The factor-graph back end (gtsam): poses and walls by robust nonlinear least squares.

Variables: one ``Pose2`` per pose (``x0 .. x{P-1}``) and one 2-vector ``(phi, rho)`` per
wall (``l0 ..``). Factors (docs/slam.md, "Model"):

- a prior on the first pose (it defines the map frame), std ``start_sigma``;
- odometry: the relative motion of consecutive poses against the believed one corrected
  for the run's scale and heading-rate bias (one 2-vector ``b0``, with a prior;
  :func:`gwslam.odometry.corrected_motion`), covariance per step from
  :func:`gwslam.odometry.step_covariances`, under a Huber kernel (wheel slips);
- one range factor per echo of a wall (:func:`gwslam.model.range_jacobians` in a
  ``gtsam.CustomFactor``), std ``range_sigma``, under a Huber kernel (the multiples the
  labels missed);
- a weak prior on each wall at the line the wall mapper fitted.

Solved by Levenberg-Marquardt from the current estimate; :class:`gtsam.Marginals` gives
each pose's covariance (what the data leave unknown shows there, e.g. the position along
a single wall).

gtsam is imported here, and this module is imported only when the back end runs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import BackendUnavailableError
from .model import SensorGeometry, predict_range, range_jacobians
from .odometry import corrected_motion, relative_motions, step_covariances
from .params import SlamParams
from .problem import Observations, Solution
from .variance import variance_components

__all__ = ["Solution", "Observations", "solve"]

gtsam: Any
try:
    import gtsam
except ImportError:  # pragma: no cover - exercised only without the extra
    gtsam = None


def _need_gtsam() -> Any:
    if gtsam is None:
        raise BackendUnavailableError(
            "the gtsam back end needs the 'gtsam' package (pip install 'gwogm[slam]')"
        )
    return gtsam


def solve(
    believed: NDArray[np.float64],
    initial: NDArray[np.float64],
    lines: NDArray[np.float64],
    obs: Observations,
    geo: SensorGeometry,
    p: SlamParams,
    *,
    marginals: bool = False,
    components: bool = False,
) -> Solution:
    """Optimise poses and walls.

    Parameters
    ----------
    believed : (P, 3) the odometry's poses (the motion measurements)
    initial : (P, 3) the starting estimate of the poses
    lines : (W, 2) the walls as fitted (start and weak prior), ``(phi rad, rho m)``
    obs : the echoes of those walls
    geo : the sensor head
    p : SlamParams
    marginals : also compute each pose's marginal covariance
    components : also compute the variance components (:mod:`gwslam.variance`) of the
        groups ``translation`` (both body-frame rows of every odometry step),
        ``heading`` (its heading row) and ``range`` (every echo)
    """
    g2 = _need_gtsam()
    from gtsam.symbol_shorthand import L, X

    believed = np.asarray(believed, dtype=np.float64)
    n_pose = believed.shape[0]
    graph = g2.NonlinearFactorGraph()
    values = g2.Values()
    huber = g2.noiseModel.mEstimator.Huber.Create(p.robust_k)
    s0 = p.start_sigma
    groups: list[list[str | None] | None] = [None]
    graph.add(
        g2.PriorFactorPose2(
            X(0), g2.Pose2(*believed[0]), g2.noiseModel.Diagonal.Sigmas(np.array([s0, s0, s0]))
        )
    )
    rel = relative_motions(believed)
    cov = step_covariances(believed, p)
    from gtsam.symbol_shorthand import B

    values.insert(B(0), np.zeros(2))
    groups.append(None)
    graph.add(
        g2.PriorFactorVector(
            B(0), np.zeros(2),
            g2.noiseModel.Diagonal.Sigmas(
                np.array([math.radians(p.heading_rate_deg), p.odometry_scale])
            ),
        )
    )  # fmt: skip
    for i in range(1, n_pose):
        noise = g2.noiseModel.Robust.Create(huber, g2.noiseModel.Gaussian.Covariance(cov[i - 1]))
        graph.add(g2.CustomFactor(noise, [X(i - 1), X(i), B(0)], _odometry_error(rel[i - 1])))
        groups.append(["translation", "translation", "heading"])
    for i in range(n_pose):
        values.insert(X(i), g2.Pose2(*initial[i]))
    wall_prior = g2.noiseModel.Diagonal.Sigmas(
        np.array([math.radians(p.wall_prior_angle_deg), p.wall_prior_range])
    )
    used = np.unique(obs.wall)
    for j in used:
        values.insert(L(int(j)), np.asarray(lines[j], dtype=np.float64))
        graph.add(g2.PriorFactorVector(L(int(j)), np.asarray(lines[j], dtype=np.float64),
                                       wall_prior))  # fmt: skip
        groups.append(None)
    range_noise = g2.noiseModel.Robust.Create(
        huber, g2.noiseModel.Isotropic.Sigma(1, p.range_sigma)
    )
    for k in range(len(obs)):
        graph.add(
            g2.CustomFactor(
                range_noise,
                [X(int(obs.pose[k])), L(int(obs.wall[k]))],
                _range_error(
                    geo, int(obs.arrangement[k]), int(obs.direction[k]), float(obs.range[k])
                ),  # fmt: skip
            )
        )
        groups.append(["range"])
    lm = g2.LevenbergMarquardtParams()
    lm.setMaxIterations(p.max_iterations)
    optimizer = g2.LevenbergMarquardtOptimizer(graph, values, lm)
    result = optimizer.optimize()
    poses = np.array([[q.x(), q.y(), q.theta()] for q in (result.atPose2(X(i))
                                                          for i in range(n_pose))])  # fmt: skip
    out_lines = np.asarray(lines, dtype=np.float64).copy()
    for j in used:
        out_lines[j] = result.atVector(L(int(j)))
    sigma = cov_xy = None
    if marginals:
        sigma, cov_xy = _pose_marginals(g2, graph, result, poses)
    vc = None
    dims = {int(X(i)): 3 for i in range(n_pose)}
    dims[int(B(0))] = 2
    dims.update({int(L(int(j))): 2 for j in used})
    if components:
        vc = variance_components(graph, result, groups, dims, robust_k=p.robust_k)
    return Solution(
        poses=poses,
        lines=out_lines,
        bias=np.asarray(result.atVector(B(0)), dtype=np.float64),
        pose_sigma=sigma,
        position_cov=cov_xy,
        iterations=int(optimizer.iterations()),
        error=float(graph.error(result)),
        components=vc,
        graph=graph,
        values=result,
        dims=dims,
    )


def _odometry_error(rel: NDArray[np.float64]) -> Any:
    """The error function of one odometry factor: the local coordinates of the actual
    relative pose about the corrected reported one; Jacobians by central differences
    (the Pose2 retraction of each pose, the bias vector)."""
    g2 = gtsam
    eps = 1e-7

    def local(a: Any, b: Any, bias: NDArray[np.float64]) -> NDArray[np.float64]:
        m = g2.Pose2(*corrected_motion(rel, bias))
        return np.asarray(m.localCoordinates(a.between(b)), dtype=np.float64)

    def error(this: Any, values: Any, jac: list[NDArray[np.float64]] | None) -> NDArray[np.float64]:
        keys = this.keys()
        a, b = values.atPose2(keys[0]), values.atPose2(keys[1])
        bias = np.asarray(values.atVector(keys[2]), dtype=np.float64)
        e = local(a, b, bias)
        if jac is not None:
            ha, hb, hbias = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 2))
            for k in range(3):
                dv = np.zeros(3)
                dv[k] = eps
                ha[:, k] = (local(a.retract(dv), b, bias) - local(a.retract(-dv), b, bias)) / (
                    2 * eps
                )
                hb[:, k] = (local(a, b.retract(dv), bias) - local(a, b.retract(-dv), bias)) / (
                    2 * eps
                )
            for k in range(2):
                dv = np.zeros(2)
                dv[k] = eps
                hbias[:, k] = (local(a, b, bias + dv) - local(a, b, bias - dv)) / (2 * eps)
            jac[0], jac[1], jac[2] = ha, hb, hbias
        return e

    return error


def _range_error(geo: SensorGeometry, arrangement: int, direction: int, z: float) -> Any:
    """The error function of one range factor (predicted minus measured, m)."""

    def error(this: Any, values: Any, jac: list[NDArray[np.float64]] | None) -> NDArray[np.float64]:
        keys = this.keys()
        q = values.atPose2(keys[0])
        line = values.atVector(keys[1])
        pose = np.array([q.x(), q.y(), q.theta()])
        if jac is None:  # an error evaluation only (the same number, without derivatives)
            return np.array([predict_range(pose, line, geo, arrangement, direction) - z])
        pred, h_pose, h_line = range_jacobians(pose, line, geo, arrangement, direction)
        jac[0] = h_pose
        jac[1] = h_line
        return np.array([pred - z])

    return error


def _pose_marginals(
    g2: Any, graph: Any, result: Any, poses: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World-frame marginal stds (P, 3) and position covariances (P, 2, 2)."""
    from gtsam.symbol_shorthand import X

    m = g2.Marginals(graph, result)
    n = poses.shape[0]
    sigma = np.empty((n, 3))
    cov_xy = np.empty((n, 2, 2))
    for i in range(n):
        cov = np.asarray(m.marginalCovariance(X(i)))
        c, s = math.cos(poses[i, 2]), math.sin(poses[i, 2])
        rot = np.array([[c, -s], [s, c]])
        world = rot @ cov[:2, :2] @ rot.T
        cov_xy[i] = world
        sigma[i] = [math.sqrt(world[0, 0]), math.sqrt(world[1, 1]), math.sqrt(cov[2, 2])]
    return sigma, cov_xy
