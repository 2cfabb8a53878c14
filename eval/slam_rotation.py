"""What turns the SLAM solution about its start: range errors or the odometry?
(docs/slam.md, "What bounds them").

For each dataset (with ``truth/pose``; only evaluation reads it) it runs ``gwslam.slam``
with the default parameters, takes the last association (echoes to walls) and the noise
levels it estimated, and solves that graph again with those levels fixed three ways:

- ``measured``: the extracted ranges;
- ``exact``: each range replaced by the one predicted exactly
  (:func:`gwslam.model.predict_range`) at the true pose from that wall's line as fitted
  to the measured ranges at the true poses (so no range error and no range bias at all);
- ``exact+white``: the same plus white noise of the estimated range std (seed 0).

For each it reports the rotation of the solution against the truth (evo's Umeyama
alignment of the positions, rotation and translation, in degrees) and the estimator's
own std of that rotation, ``sqrt(g^T C g)`` with ``C`` the solution's covariance
(the inverse of gtsam's linearised information) and ``g`` the linear functional of the
pose increments that the alignment's rotation is, to first order::

    python -m eval.slam_rotation data/paper-lab-plate-v3-s*.h5 -o rotation.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

__all__ = ["alignment_angle", "rotation_std", "study_rotation", "main"]


def alignment_angle(est: NDArray[np.float64], true: NDArray[np.float64]) -> float:
    """rad, the rotation of the positions ``est`` relative to ``true``: the best
    ``est ~ R(angle) true`` after removing their centroids (Umeyama / Kabsch in 2-D,
    as ``evo_ape -a``)."""
    a = est[:, :2] - est[:, :2].mean(0)
    b = true[:, :2] - true[:, :2].mean(0)
    h = a.T @ b
    return -math.atan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])


def rotation_std(sol: Any) -> float:
    """rad, the estimator's std of :func:`alignment_angle` of its own solution (module
    docstring); ``sol`` a :class:`gwslam.gtsam_backend.Solution`."""
    from gtsam.symbol_shorthand import X

    from gwslam.variance import information

    info, off = information(sol.graph, sol.values, sol.dims)
    cov = np.linalg.inv(info)
    p = sol.poses
    c = p[:, :2] - p[:, :2].mean(0)
    s = float(np.sum(c**2))
    g = np.zeros(info.shape[0])
    for i in range(len(p)):
        h = p[i, 2]
        rot = np.array([[math.cos(h), -math.sin(h)], [math.sin(h), math.cos(h)]])
        o = off[int(X(i))]
        g[o : o + 2] = rot.T @ (np.array([-c[i, 1], c[i, 0]]) / s)  # body-frame increments
    return math.sqrt(float(g @ cov @ g))


def _fit_lines(obs: Any, lines: NDArray[np.float64], true: NDArray[np.float64], geo: Any) -> Any:
    """Each wall's (phi, rho) by Gauss-Newton on its ranges at the true poses (rows off
    by more than 5 mm after the first pass left out: multiples the labels missed)."""
    from gwslam.model import range_jacobians

    out = lines.copy()
    for j in np.unique(obs.wall):
        rows = np.flatnonzero(obs.wall == j)
        keep = np.ones(rows.size, dtype=bool)
        for it in range(8):
            r = np.empty(rows.size)
            jac = np.empty((rows.size, 2))
            for m, k in enumerate(rows):
                z, _, hl = range_jacobians(
                    true[obs.pose[k]], out[j], geo, int(obs.arrangement[k]), int(obs.direction[k])
                )
                r[m], jac[m] = z - obs.range[k], hl[0]
            if it == 1:
                keep = np.abs(r - np.median(r)) < 0.005
            step = np.linalg.lstsq(jac[keep], -r[keep], rcond=None)[0]
            out[j] = out[j] + step
    return out


def study_rotation(path: str | Path) -> dict[str, Any]:
    """The record of one dataset (module docstring)."""
    import gwslam
    import ogm
    from gwslam.gtsam_backend import Observations, solve
    from gwslam.model import SensorGeometry, predict_range
    from gwslam.pipeline import observations_of, walls_at
    from ogm.echoes import extract_echoes

    ds = ogm.read_dataset(path)
    if ds.truth is None or ds.truth.pose is None:
        raise SystemExit(f"{path}: no truth/pose")
    true = np.asarray(ds.truth.pose)
    p = ogm.MappingParams.from_dataset(ds, model="wall").resolved(ds)
    table = extract_echoes(ds, p)
    geo = SensorGeometry.from_dataset(ds)
    res = gwslam.slam(ds, p, gwslam.SlamParams(), echoes=table)
    sp = gwslam.SlamParams(
        noise="fixed", odometry_translation=res.odometry_translation,
        odometry_heading_deg=res.odometry_heading_deg, range_sigma=res.range_sigma,
    )  # fmt: skip
    found, _ = walls_at(dataclasses.replace(ds, pose=res.poses), table, p, sp.tolerances[-1])
    found_obs, lines = observations_of(found, table)
    obs = cast(Observations, found_obs)
    tl = _fit_lines(obs, lines, true, geo)
    exact = np.array([
        predict_range(true[obs.pose[k]], tl[obs.wall[k]], geo, int(obs.arrangement[k]),
                      int(obs.direction[k]))
        for k in range(len(obs))
    ])  # fmt: skip
    noisy = exact + np.random.default_rng(0).normal(0.0, res.range_sigma, exact.size)
    rec: dict[str, Any] = {
        "dataset": str(path),
        "noise": [res.odometry_translation, res.odometry_heading_deg, res.range_sigma],
    }
    for name, z in (("measured", None), ("exact", exact), ("exact+white", noisy)):
        o = obs if z is None else dataclasses.replace(obs, range=z)
        sol = solve(ds.pose, res.poses, lines if z is None else tl, o, geo, sp)
        err = np.hypot(*(sol.poses[:, :2] - true[:, :2]).T)
        rec[name] = {
            "rotation_deg": math.degrees(alignment_angle(sol.poses, true)),
            "rotation_std_deg": math.degrees(rotation_std(sol)),
            "ape_rmse_mm": float(np.sqrt(np.mean(err**2)) * 1e3),
        }
    return rec


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m eval.slam_rotation", description=__doc__)
    ap.add_argument("datasets", nargs="+", metavar="DATA.h5")
    ap.add_argument("-o", "--output", required=True, metavar="OUT.json")
    args = ap.parse_args(argv)
    recs = []
    print("| dataset | rotation measured deg | its std deg | rotation exact ranges deg "
          "| exact + white deg |")  # fmt: skip
    print("| --- | --- | --- | --- | --- |")
    for d in args.datasets:
        r = study_rotation(d)
        recs.append(r)
        print(
            f"| {Path(d).stem} | {r['measured']['rotation_deg']:.2f} | "
            f"{r['measured']['rotation_std_deg']:.2f} | {r['exact']['rotation_deg']:.2f} | "
            f"{r['exact+white']['rotation_deg']:.2f} |",
            flush=True,
        )
    Path(args.output).write_text(json.dumps(recs, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
