"""Guided-wave SLAM over a dataset: walls as landmarks, echoes as ranges, odometry as
the motion model (docs/slam.md).

The echoes are extracted once (a range does not depend on the pose). Then, from the
believed poses, the outer loop alternates

1. association: place the echoes at the current poses and run the wall mapper
   (:func:`ogm.wall_model.extract_walls`, with ``wall_tolerance`` from coarse to fine,
   ``SlamParams.tolerances``); each echo the mapper gives to a wall is a range
   observation of that wall, every other echo is left out;
2. estimation: the back end (:func:`gwslam.gtsam_backend.solve`, or the particle
   filter :func:`gwslam.pf_backend.solve`) moves poses and walls to agree with the
   odometry and the ranges.

The map is then built by ogm from the corrected poses (:func:`slam_map`). Nothing here
reads ``truth``: only the A-scans' echoes, the believed poses and the sensor geometry.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from gwcore.frames import beam_angles, sensor_to_world, wrap_angle
from ogm import echo_labels
from ogm.dataset import Dataset
from ogm.echoes import EchoTable, extract_echoes, normalisation
from ogm.mapfile import OccupancyMap
from ogm.mapping import build_map, cones_of
from ogm.params import MappingParams
from ogm.wall_model import WallSet, extract_walls

from .errors import SlamInputError
from .model import SensorGeometry
from .params import BACKENDS, SlamParams
from .variance import VarianceComponents

if TYPE_CHECKING:
    from .problem import Observations

__all__ = [
    "SlamResult", "slam", "slam_map", "check_backend", "reposition", "observations_of",
    "reestimated", "estimate_noise", "walls_at",
]  # fmt: skip

#: A variance factor this close to 1 ends the noise rounds.
_STEADY = 0.02


@dataclass(frozen=True)
class SlamResult:
    """What the estimator made of a dataset.

    Attributes
    ----------
    poses : (P, 3) float, corrected x m, y m, heading rad
    believed : (P, 3) float, the dataset's poses
    pose_sigma : (P, 3) float, marginal std of x (m), y (m), heading (rad), world frame
    position_cov : (P, 2, 2) float, marginal covariance of the position, m^2
    lines : (W, 2) float, the walls of the last association, ``(phi rad, rho m)``
    heading_rate : float, rad per m, the odometry's estimated heading-rate bias
    scale : float, the odometry's estimated scale error (it reports ``1 + scale`` times
        the distance)
    n_observations : int, echoes used as ranges in the last solve
    iterations : int, outer iterations run
    backend : str
    odometry_translation, odometry_heading_deg, range_sigma : float
        The noise levels of the final solve (m per sqrt(m), deg per sqrt(m), m): the
        ``SlamParams`` ones with ``noise="fixed"``, else as estimated from the data
    """

    poses: NDArray[np.float64]
    believed: NDArray[np.float64]
    pose_sigma: NDArray[np.float64]
    position_cov: NDArray[np.float64]
    lines: NDArray[np.float64]
    heading_rate: float
    scale: float
    n_observations: int
    iterations: int
    backend: str
    odometry_translation: float
    odometry_heading_deg: float
    range_sigma: float


def reposition(table: EchoTable, ds: Dataset) -> EchoTable:
    """The echo table with each echo's generator position ``x, y`` (m) and beam
    direction ``theta`` (rad, wrapped) taken from the poses of ``ds`` (as
    :func:`ogm.echoes.extract_echoes` computes them) and its label reset."""
    pose = table.pose.astype(np.intp)
    arr = table.arrangement.astype(np.intp)
    gen = sensor_to_world(ds.pose, ds.arrangement, ds.generator_offset)[pose, arr]
    beam = beam_angles(ds.pose, ds.arrangement)[pose, arr]
    theta = wrap_angle(beam + np.where(table.direction < 0, math.pi, 0.0))
    return dataclasses.replace(
        table,
        x=np.ascontiguousarray(gen[:, 0]),
        y=np.ascontiguousarray(gen[:, 1]),
        theta=np.asarray(theta, dtype=np.float64),
        label=np.full(len(table), echo_labels.UNLABELLED, dtype=np.int8),
    )


def observations_of(found: WallSet, table: EchoTable) -> tuple[object, NDArray[np.float64]]:
    """The range observations of the walls found (an echo of a wall's ``support``
    observes that wall) and the walls' lines ``(phi, rho)``, (W, 2)."""
    from .problem import Observations

    rows = [w.support for w in found.walls]
    wall = np.concatenate([np.full(r.size, j, dtype=np.intp) for j, r in enumerate(rows)]
                          ) if rows else np.zeros(0, dtype=np.intp)  # fmt: skip
    sel = np.concatenate(rows).astype(np.intp) if rows else np.zeros(0, dtype=np.intp)
    obs = Observations(
        pose=table.pose[sel].astype(np.intp),
        arrangement=table.arrangement[sel].astype(np.intp),
        direction=table.direction[sel].astype(np.int64),
        range=table.range[sel].astype(np.float64),
        wall=wall,
    )
    lines = np.array([[w.phi, w.rho] for w in found.walls], dtype=np.float64).reshape(-1, 2)
    return obs, lines


def reestimated(sp: SlamParams, vc: VarianceComponents) -> tuple[SlamParams, bool]:
    """``sp`` with its noise levels rescaled by the variance components ``vc`` (a std by
    the square root of its group's factor, within the ``SlamParams`` bounds), and
    whether every factor was within 2 % of 1 (the estimate is steady)."""
    f = vc.factor
    if sp.odometry_components == "joint":
        num = vc.squares["translation"] + vc.squares["heading"]
        den = vc.expected["translation"] + vc.expected["heading"]
        ft = fh = num / den if den > 1e-9 else math.nan
    else:
        ft, fh = f["translation"], f["heading"]
    fr = f["range"] if sp.estimate_range_sigma else 1.0

    def scaled(v: float, factor: float, bounds: tuple[float, float]) -> float:
        if not math.isfinite(factor):
            return v
        return float(min(max(v * math.sqrt(factor), bounds[0]), bounds[1]))

    deg = sp.heading_bounds_deg
    new = dataclasses.replace(
        sp,
        odometry_translation=scaled(sp.odometry_translation, ft, sp.translation_bounds),
        odometry_heading_deg=scaled(sp.odometry_heading_deg, fh, deg),
        range_sigma=scaled(sp.range_sigma, fr, sp.range_sigma_bounds),
    )
    steady = all(
        (not math.isfinite(x)) or abs(x - 1.0) <= _STEADY
        or (a == b)  # held at a bound: no further change
        for x, a, b in (
            (ft, new.odometry_translation, sp.odometry_translation),
            (fh, new.odometry_heading_deg, sp.odometry_heading_deg),
            (fr, new.range_sigma, sp.range_sigma),
        )
    )  # fmt: skip
    return new, steady


def estimate_noise(
    believed: NDArray[np.float64],
    initial: NDArray[np.float64],
    lines: NDArray[np.float64],
    obs: Observations,
    geo: SensorGeometry,
    sp: SlamParams,
    rounds: int | None = None,
) -> SlamParams:
    """``sp`` with its noise levels estimated from one association: up to ``rounds``
    (default ``sp.noise_rounds``) solves, each followed by :func:`reestimated`, from
    ``initial``; stops early when the estimate is steady."""
    from .gtsam_backend import solve

    est = initial
    for _ in range(sp.noise_rounds if rounds is None else rounds):
        sol = solve(believed, est, lines, obs, geo, sp, components=True)
        est = sol.poses
        assert sol.components is not None
        sp, steady = reestimated(sp, sol.components)
        if steady:
            break
    return sp


def walls_at(
    ds: Dataset, table: EchoTable, p: MappingParams, tolerance: float
) -> tuple[WallSet, EchoTable]:
    """The association step of the loop: ``table``'s echoes placed at ``ds.pose``
    (:func:`reposition`) and the wall mapper run on them with ``wall_tolerance`` =
    ``tolerance`` (m). Returns the walls (their echoes' labels say which echo observes
    which wall) and the placed echo table."""
    placed = reposition(table, ds)
    cones = cones_of(ds, placed, p)
    pk = dataclasses.replace(p, wall_tolerance=tolerance)
    found = extract_walls(
        placed, cones, pk, z_ref=float(ds.attrs.get("reference_distance", 1.0)),
        edge_units=normalisation(ds, p) != "direct",
    )  # fmt: skip
    return found, placed


def check_backend(backend: str, sp: SlamParams) -> None:
    """Raise :class:`SlamInputError` unless ``backend`` is known and can run with
    ``sp`` (the pf back end takes the noise levels as given)."""
    if backend not in BACKENDS:
        raise SlamInputError(f"unknown SLAM back end {backend!r}; known: {', '.join(BACKENDS)}")
    if backend == "pf" and sp.noise == "estimated":
        raise SlamInputError(
            "noise='estimated' (gwogm slam --noise estimated) needs the gtsam back end: the "
            "pf back end takes the noise levels as given (noise='fixed')"
        )


def slam(
    ds: Dataset,
    params: MappingParams | None = None,
    slam_params: SlamParams | None = None,
    *,
    backend: str = "gtsam",
    echoes: EchoTable | None = None,
) -> SlamResult:
    """Correct the believed poses of ``ds`` from its echoes (module docstring).

    Parameters
    ----------
    ds : Dataset (its ``truth`` is never read)
    params : MappingParams, optional; default :meth:`MappingParams.from_dataset`
    slam_params : SlamParams, optional
    backend : one of :data:`gwslam.params.BACKENDS`
    echoes : EchoTable, optional; extracted from ``ds`` when not given

    Raises
    ------
    SlamInputError
        An unknown back end, fewer than two poses, or no wall to localise against.
    BackendUnavailableError
        The back end's library is not installed.
    """
    sp = slam_params or SlamParams()
    check_backend(backend, sp)
    if backend == "pf":
        from .pf_backend import solve
    else:
        from .gtsam_backend import solve

    p = (params or MappingParams.from_dataset(ds)).resolved(ds)
    believed = np.asarray(ds.pose, dtype=np.float64)
    if believed.shape[0] < 2:
        raise SlamInputError(f"{ds.path}: SLAM needs at least two poses")
    table = echoes if echoes is not None else extract_echoes(ds, p)
    geo = SensorGeometry.from_dataset(ds)
    est = believed.copy()
    sol = None
    done = 0
    n = len(sp.tolerances)
    estimating = sp.noise == "estimated"
    for k, tol in enumerate(sp.tolerances):
        found, _ = walls_at(dataclasses.replace(ds, pose=est), table, p, tol)
        found_obs, found_lines = observations_of(found, table)
        if len(found_obs) == 0:  # type: ignore[arg-type]
            if sol is None:
                raise SlamInputError(
                    f"{ds.path}: the wall mapper found no wall to localise against"
                )
            break  # keep the last association that found walls
        obs, lines = found_obs, found_lines
        last = k == n - 1
        vce = estimating and tol <= sp.noise_from_tolerance
        sol = solve(believed, est, lines, obs, geo, sp, components=vce)  # type: ignore[arg-type]
        moved = float(np.max(np.hypot(*(sol.poses[:, :2] - est[:, :2]).T)))
        est = sol.poses
        done = k + 1
        if vce:
            assert sol.components is not None
            sp, _ = reestimated(sp, sol.components)
        if last or (moved < sp.converged and tol == sp.tolerances[-1]):
            break
    assert sol is not None
    if estimating:
        sp = estimate_noise(believed, est, lines, obs, geo, sp)  # type: ignore[arg-type]
    if sol.pose_sigma is None:
        # the reported poses and marginals are those of one solve with the final noise
        sol = solve(believed, est, lines, obs, geo, sp, marginals=True)  # type: ignore[arg-type]
    est = sol.poses
    assert sol.pose_sigma is not None and sol.position_cov is not None
    return SlamResult(
        poses=est,
        believed=believed,
        pose_sigma=sol.pose_sigma,
        position_cov=sol.position_cov,
        lines=sol.lines,
        heading_rate=float(sol.bias[0]),
        scale=float(sol.bias[1]),
        n_observations=len(obs),  # type: ignore[arg-type]
        iterations=done,
        backend=backend,
        odometry_translation=sp.odometry_translation,
        odometry_heading_deg=sp.odometry_heading_deg,
        range_sigma=sp.range_sigma,
    )


def slam_map(
    ds: Dataset,
    params: MappingParams | None = None,
    slam_params: SlamParams | None = None,
    *,
    backend: str = "gtsam",
) -> tuple[OccupancyMap, SlamResult]:
    """:func:`slam`, then ogm's map from the corrected poses (its echo table placed at
    them), carrying the corrected trajectory (``slam_pose``, ``slam_sigma``)."""
    check_backend(backend, slam_params or SlamParams())  # before the echoes are extracted
    p = (params or MappingParams.from_dataset(ds)).resolved(ds)
    table = extract_echoes(ds, p)
    res = slam(ds, p, slam_params, backend=backend, echoes=table)
    corrected = dataclasses.replace(ds, pose=res.poses)
    m = build_map(corrected, p, echoes=reposition(table, corrected))
    m = dataclasses.replace(m, slam_pose=res.poses, slam_sigma=res.pose_sigma, slam_backend=backend)
    return m, res
