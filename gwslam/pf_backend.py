"""The particle-filter back end: FastSLAM 2.0 with walls as landmarks.

The Rao-Blackwellised particle filter of Montemerlo et al. (FastSLAM 2.0, IJCAI 2003),
the estimator the guided-wave SLAM literature uses (Ouabi, Pradalier et al., RA-L 2021).
Each particle carries one trajectory, the run's odometry bias ``(heading rate rad/m,
scale)`` and, per wall, a Kalman filter of its line ``(phi rad, rho m)`` started at the
line the wall mapper fitted with the same weak prior as the gtsam back end's
(``wall_prior_angle_deg``, ``wall_prior_range``). The same models as there
(:mod:`gwslam.model`, :mod:`gwslam.odometry`, docs/slam.md "Model"); per pose:

1. *Motion.* The reported step corrected for the particle's bias
   (:func:`gwslam.odometry.corrected_motion`), with the odometry's random walks
   (:func:`gwslam.odometry.step_covariances`), or, with probability ``1 -
   exp(-pf_slip_rate d)``, a slip: ``pf_slip_sigma`` more along the step (wheels that
   spin or skid lose or gain distance along the track, docs/errors.md, not across it;
   the gtsam back end's Huber kernel on the odometry does this job there).
2. *Proposal* (what makes it FastSLAM 2.0): for each of the two motion components, the
   predicted pose is updated by the pose's echoes (an extended Kalman filter, one range
   at a time, the wall's uncertainty added to the range std); a component is drawn by
   its marginal likelihood, the pose from its Gaussian, and the particle's weight is
   multiplied by the mixture's likelihood. A slip is thus found where the echoes put it.
3. *Walls.* Each echo updates its wall's filter at the drawn pose.
4. *Resampling*, systematic, when the effective sample size is below half the
   particles; the biases are then moved by Liu and West's kernel shrinkage (J. Liu, M.
   West, "Combined parameter and state estimation in simulation-based filtering",
   2001; ``a`` = 0.98), which keeps their spread without letting it grow.

Echoes whose normalised innovation exceeds ``robust_k`` have their variance scaled by
``|u| / k`` (Huber's weight) and Huber's likelihood, as the gtsam back end's kernel.

Outputs: the poses are the weighted mean of the last particles' paths (their ancestors
back to the start; the heading a circular mean), the walls and bias their weighted
means. ``pose_sigma`` and ``position_cov`` are the filter's weighted spread at each
pose just after its update, the *filtering* marginal: it knows the echoes up to that
pose only, so it is at least the smoothed marginal gtsam reports. The noise levels are
taken as given: their estimate (:mod:`gwslam.variance`) needs a least-squares solution.

NumPy only, vectorised over the particles; the draws come from ``pf_seed``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .model import SensorGeometry, range_jacobians_many
from .odometry import relative_motions, step_covariances
from .params import SlamParams
from .problem import Observations, Solution

__all__ = ["solve", "LIU_WEST_A"]

#: Liu and West's shrinkage of the static parameters after resampling (their
#: discount 0.99 gives a = (3 d - 1) / (2 d) = 0.985; rounded down for a little more
#: spread over the short runs here).
LIU_WEST_A = 0.98


def _huber(u: NDArray[np.float64], k: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Huber's weight ``min(1, k/|u|)`` and loss (0.5 u^2, or k |u| - 0.5 k^2) of
    normalised residuals ``u``."""
    a = np.abs(u)
    big = a > k
    weight = np.where(big, k / np.where(big, a, 1.0), 1.0)
    loss = np.where(big, k * a - 0.5 * k * k, 0.5 * u * u)
    return weight, loss


def _range_update(
    mean: NDArray[np.float64], cov: NDArray[np.float64], z: float, pred: NDArray[np.float64],
    h: NDArray[np.float64], extra: NDArray[np.float64] | float, k: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """One scalar range's Kalman update of N Gaussians ``mean`` (N, n), ``cov``
    (N, n, n) with the measurement derivative ``h`` (N, n) and ``extra`` variance
    (range noise and the part not in ``mean``), under Huber's weight; returns the
    updated mean and covariance and the log-likelihood (N,) of ``z`` (0 where the
    prediction is nan: that echo is left out for that particle)."""
    ok = np.isfinite(pred)
    innov = np.where(ok, z - np.where(ok, pred, 0.0), 0.0)
    ph = np.einsum("nij,nj->ni", cov, h)
    s = np.einsum("ni,ni->n", h, ph) + extra
    u = innov / np.sqrt(s)
    weight, loss = _huber(u, k)
    s_eff = s / weight
    gain = np.where(ok[:, None], ph / s_eff[:, None], 0.0)
    mean = mean + gain * innov[:, None]
    cov = cov - gain[:, :, None] * ph[:, None, :]
    cov = 0.5 * (cov + np.swapaxes(cov, 1, 2))
    loglik = np.where(ok, -0.5 * np.log(2.0 * math.pi * s) - loss, 0.0)
    return mean, cov, loglik


def _systematic(w: NDArray[np.float64], rng: np.random.Generator) -> NDArray[np.intp]:
    """Systematic resampling of normalised weights ``w``: indices (N,)."""
    n = w.size
    edges = np.cumsum(w)
    edges[-1] = 1.0
    return np.searchsorted(edges, (rng.random() + np.arange(n)) / n).astype(np.intp)


def _weighted_spread(
    w: NDArray[np.float64], x: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Weighted std of x, y, heading (3,) and the position covariance (2, 2) of
    particles ``x`` (N, 3) with normalised weights ``w``."""
    mx = w @ x[:, :2]
    d = x[:, :2] - mx
    cov = (w[:, None] * d).T @ d
    h = math.atan2(float(w @ np.sin(x[:, 2])), float(w @ np.cos(x[:, 2])))
    dh = np.remainder(x[:, 2] - h + math.pi, 2.0 * math.pi) - math.pi
    sig = np.array([math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1]), math.sqrt(float(w @ dh**2))])
    return sig, cov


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
    """Filter the poses and walls (module docstring); the arguments are those of
    :func:`gwslam.gtsam_backend.solve`. A filter runs forward from the first pose, so
    ``initial`` is not used; the filtering marginals are always computed (``marginals``
    is accepted for the same call), variance components never (``components`` must be
    False)."""
    if components:
        raise ValueError("the pf back end estimates no variance components")
    del initial, marginals
    believed = np.asarray(believed, dtype=np.float64)
    n_pose = believed.shape[0]
    n = p.pf_particles
    k_rob = p.robust_k
    rng = np.random.default_rng(p.pf_seed)
    rel = relative_motions(believed)
    step_len = np.hypot(rel[:, 0], rel[:, 1])
    cov = step_covariances(believed, p)
    r_var = p.range_sigma**2

    x = believed[0] + p.start_sigma * rng.standard_normal((n, 3))
    bias = np.column_stack([
        math.radians(p.heading_rate_deg) * rng.standard_normal(n),
        p.odometry_scale * rng.standard_normal(n),
    ])  # fmt: skip
    lines = np.asarray(lines, dtype=np.float64).reshape(-1, 2)
    wall_mean = np.broadcast_to(lines, (n, *lines.shape)).copy()
    prior = np.diag([math.radians(p.wall_prior_angle_deg) ** 2, p.wall_prior_range**2])
    wall_cov = np.broadcast_to(prior, (n, lines.shape[0], 2, 2)).copy()
    logw = np.zeros(n)

    order = np.argsort(obs.pose, kind="stable")
    starts = np.searchsorted(obs.pose[order], np.arange(n_pose + 1))
    history = np.empty((n_pose, n, 3))
    parents = np.empty((n_pose, n), dtype=np.intp)
    sigma = np.empty((n_pose, 3))
    cov_xy = np.empty((n_pose, 2, 2))
    log_evidence = 0.0
    identity = np.arange(n, dtype=np.intp)

    for i in range(n_pose):
        rows = order[starts[i] : starts[i + 1]]
        echoes = [(int(obs.wall[r]), int(obs.arrangement[r]), int(obs.direction[r]),
                   float(obs.range[r])) for r in rows]  # fmt: skip
        if i > 0:  # the first pose is known (its prior): its echoes only update the walls
            moves = _motion(x, bias, rel[i - 1], float(step_len[i - 1]), cov[i - 1], p)
            proposals = [
                _proposal(mu0, q, prob, echoes, wall_mean, wall_cov, geo, r_var, k_rob)
                for mu0, q, prob in moves
            ]
            x, mix = _draw(proposals, rng)
            logw = logw + mix
        for j, a, dr, z in echoes:
            pred, _, hl = range_jacobians_many(x, wall_mean[:, j], geo, a, dr)
            wall_mean[:, j], wall_cov[:, j], _ = _range_update(
                wall_mean[:, j], wall_cov[:, j], z, pred, hl, r_var, k_rob
            )
        top_w = float(logw.max())
        w = np.exp(logw - top_w)
        total = float(w.sum())
        log_evidence += top_w + math.log(total / n)
        w /= total
        logw = np.log(np.maximum(w, 1e-300))
        history[i] = x
        sigma[i], cov_xy[i] = _weighted_spread(w, x)
        parents[i] = identity
        if i < n_pose - 1 and 1.0 / float(w @ w) < 0.5 * n:
            idx = _systematic(w, rng)
            parents[i] = idx
            x, bias = x[idx], bias[idx]
            wall_mean, wall_cov = wall_mean[idx], wall_cov[idx]
            logw = np.zeros(n)
            bias = _liu_west(bias, rng)

    w = np.exp(logw - logw.max())
    w /= w.sum()
    paths = np.empty((n_pose, n, 3))
    lineage = identity
    for i in range(n_pose - 1, -1, -1):
        paths[i] = history[i, lineage]
        if i > 0:
            lineage = parents[i - 1][lineage]
    poses = np.empty((n_pose, 3))
    poses[:, :2] = np.einsum("n,pnk->pk", w, paths[:, :, :2])
    poses[:, 2] = np.arctan2(np.sin(paths[:, :, 2]) @ w, np.cos(paths[:, :, 2]) @ w)
    out_lines = lines.copy()
    used = np.unique(obs.wall)
    out_lines[used] = np.einsum("n,nwk->wk", w, wall_mean[:, used])
    return Solution(
        poses=poses,
        lines=out_lines,
        bias=w @ bias,
        pose_sigma=sigma,
        position_cov=cov_xy,
        iterations=1,
        error=-log_evidence,
    )


def _liu_west(theta: NDArray[np.float64], rng: np.random.Generator) -> NDArray[np.float64]:
    """Liu and West's kernel move of equally weighted parameters ``theta`` (N, k):
    shrink towards the mean by :data:`LIU_WEST_A`, add Gaussian noise of the cloud's
    covariance times ``1 - a^2`` (mean and covariance kept)."""
    a = LIU_WEST_A
    mean = theta.mean(axis=0)
    vals, vecs = np.linalg.eigh(np.atleast_2d(np.cov(theta, rowvar=False)))
    root = vecs * np.sqrt(np.maximum(vals, 0.0))  # a square root of a PSD covariance
    noise = rng.standard_normal(theta.shape) @ root.T
    return a * theta + (1.0 - a) * mean + math.sqrt(1.0 - a * a) * noise


#: One echo of a pose: wall index, arrangement index, direction (+1 / -1), range m.
Echo = tuple[int, int, int, float]


def _motion(
    x: NDArray[np.float64], bias: NDArray[np.float64], rel: NDArray[np.float64], d: float,
    cov: NDArray[np.float64], p: SlamParams,
) -> list[tuple[NDArray[np.float64], NDArray[np.float64], float]]:  # fmt: skip
    """The motion model's components for particles ``x`` (N, 3) with biases (N, 2)
    after the reported step ``rel`` (3,) of length ``d`` m with body-frame covariance
    ``cov`` (3, 3): ``(predicted pose (N, 3), covariance (N, 3, 3), probability)`` of
    the random walk and of a slip (left out when ``pf_slip_rate`` is 0)."""
    n = x.shape[0]
    scale = 1.0 / (1.0 + bias[:, 1])
    mx, my = rel[0] * scale, rel[1] * scale
    c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
    mu0 = np.column_stack(
        [x[:, 0] + c * mx - s * my, x[:, 1] + s * mx + c * my,
         x[:, 2] + rel[2] + bias[:, 0] * d]
    )  # fmt: skip
    # the body-frame translation covariance is isotropic: the same in the world
    q_walk = np.broadcast_to(np.diag(np.diag(cov)), (n, 3, 3)).copy()
    p_slip = -math.expm1(-p.pf_slip_rate * d)
    if p_slip <= 0.0:
        return [(mu0, q_walk, 1.0)]
    # a slip loses or gains distance along the step, not across it
    ux, uy = c * mx - s * my, s * mx + c * my  # the step in the world frame
    norm = np.maximum(np.hypot(ux, uy), 1e-12)
    ux, uy = ux / norm, uy / norm
    slip_var = p.pf_slip_sigma**2
    q_slip = q_walk.copy()
    q_slip[:, 0, 0] += slip_var * ux * ux
    q_slip[:, 0, 1] += slip_var * ux * uy
    q_slip[:, 1, 0] += slip_var * ux * uy
    q_slip[:, 1, 1] += slip_var * uy * uy
    return [(mu0, q_walk, 1.0 - p_slip), (mu0, q_slip, p_slip)]


def _proposal(
    mu0: NDArray[np.float64], q: NDArray[np.float64], prob: float, echoes: list[Echo],
    wall_mean: NDArray[np.float64], wall_cov: NDArray[np.float64], geo: SensorGeometry,
    r_var: float, k: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """One motion component updated by the pose's echoes (each wall's uncertainty added
    to the range's): the proposal's mean (N, 3), covariance (N, 3, 3) and the log of
    ``prob`` times the echoes' likelihood (N,)."""
    mu, sig = mu0.copy(), q.copy()
    ll = np.full(mu.shape[0], math.log(prob))
    for j, a, dr, z in echoes:
        pred, hx, hl = range_jacobians_many(mu, wall_mean[:, j], geo, a, dr)
        extra = np.einsum("ni,nij,nj->n", hl, wall_cov[:, j], hl) + r_var
        mu, sig, lr = _range_update(mu, sig, z, pred, hx, extra, k)
        ll = ll + lr
    return mu, sig, ll


def _draw(
    proposals: list[tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]],
    rng: np.random.Generator,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A component per particle by its marginal likelihood, then a pose from its
    Gaussian: the poses (N, 3) and the log of the mixture's likelihood (N,), the
    particles' weight update."""
    stacked = np.stack([ll for _, _, ll in proposals])  # (components, N)
    top = stacked.max(axis=0)
    mix = top + np.log(np.exp(stacked - top).sum(axis=0))
    n = stacked.shape[1]
    pick = np.zeros(n, dtype=np.intp)
    if len(proposals) == 2:
        pick = (rng.random(n) < np.exp(stacked[1] - mix)).astype(np.intp)
    mu = np.where(pick[:, None] == 0, proposals[0][0], proposals[-1][0])
    sig = np.where(pick[:, None, None] == 0, proposals[0][1], proposals[-1][1])
    vals, vecs = np.linalg.eigh(sig)
    root = vecs * np.sqrt(np.maximum(vals, 0.0))[:, None, :]
    return mu + np.einsum("nij,nj->ni", root, rng.standard_normal((n, 3))), mix
