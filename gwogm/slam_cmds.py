"""``gwogm slam``: dataset -> corrected trajectory and the map built from it
(docs/slam.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from gwcore.outputs import OutputSet

from . import options
from .simulate_cmds import add_max_memory_option

__all__ = ["register"]


def _tum_default(map_path: str) -> str:
    """``MAP.tum`` beside ``MAP.h5`` (the suffix replaced, or ``.tum`` appended)."""
    p = Path(map_path)
    return str(p.with_suffix(".tum") if p.suffix.lower() in (".h5", ".hdf5") else
               p.with_name(p.name + ".tum"))  # fmt: skip


def _slam(args: argparse.Namespace) -> int:
    import numpy as np

    import ogm
    from gwcore.resources import check_memory
    from gwslam import SlamParams, slam_map, write_tum
    from gwslam.errors import SlamInputError
    from ogm.budget import map_memory
    from ogm.wall_files import write_walls_geojson
    from ogm.walls import Walls

    noise = args.noise or ("fixed" if args.backend == "pf" else "estimated")
    if args.backend != "pf" and (args.particles is not None or args.seed is not None):
        raise SlamInputError("--particles and --seed are options of --backend pf")
    dataset = options.input_file(args.dataset, what="dataset")
    tum = args.tum if args.tum is not None else _tum_default(args.output)
    with OutputSet(inputs=[dataset]) as out:
        staged_map = out.file(args.output, "-o")
        staged_tum = out.file(tum, "--tum")
        staged_png = None if args.png is None else out.file(args.png, "--png")
        staged_geojson = None if args.walls is None else out.file(args.walls, "--walls")
        ds = ogm.read_dataset(dataset)
        params = ogm.MappingParams.from_dataset(ds, model="wall")
        check_memory(map_memory(ds, params), args.max_memory, f"mapping {dataset}")
        defaults = SlamParams()
        sp = SlamParams(
            range_sigma=args.range_sigma if args.range_sigma is not None
            else defaults.range_sigma,
            odometry_translation=args.odometry_translation
            if args.odometry_translation is not None else defaults.odometry_translation,
            odometry_heading_deg=args.odometry_heading_deg
            if args.odometry_heading_deg is not None else defaults.odometry_heading_deg,
            odometry_scale=args.odometry_scale if args.odometry_scale is not None
            else defaults.odometry_scale,
            noise=noise,
            pf_particles=args.particles if args.particles is not None
            else defaults.pf_particles,
            pf_seed=args.seed if args.seed is not None else defaults.pf_seed,
        )  # fmt: skip
        m, res = slam_map(ds, params, sp, backend=args.backend)
        ogm.write_map(m, staged_map)
        write_tum(res.poses, staged_tum)
        if staged_png is not None:
            ogm.write_png(m, staged_png)
        if staged_geojson is not None:
            write_walls_geojson(m.walls if m.walls is not None else Walls.empty(), staged_geojson)
    moved = np.hypot(*(res.poses[:, :2] - res.believed[:, :2]).T)
    nw = 0 if m.walls is None else len(m.walls)
    print(
        f"{args.output}: {len(res.poses)} poses corrected by {res.backend} "
        f"({res.iterations} associations, {res.n_observations} ranges to "
        f"{len(res.lines)} walls); moved up to {moved.max() * 1e3:.1f} mm from odometry"
    )
    print(
        f"largest position std {res.pose_sigma[:, :2].max() * 1e3:.1f} mm, heading std "
        f"{np.degrees(res.pose_sigma[:, 2].max()):.2f} deg; map {nw} walls; trajectory {tum}"
    )
    print(
        f"noise ({noise}): odometry {res.odometry_translation * 1e3:.2f} mm/sqrt(m), "
        f"{res.odometry_heading_deg:.3f} deg/sqrt(m); ranges {res.range_sigma * 1e3:.2f} mm"
    )
    return 0


#: ``gwslam.BACKENDS`` and ``gwslam.params.NOISE`` (tested equal), spelled here so that
#: building the parser imports no mapping code.
BACKENDS = ("gtsam", "pf")
NOISE = ("estimated", "fixed")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "slam", help="correct the odometry from the echoes (walls as landmarks) and map"
    )
    p.add_argument("dataset", metavar="DATA.h5", help="gwogm.dataset file (measured or simulated)")
    p.add_argument(
        "-o", "--output", required=True, metavar="MAP.h5",
        help="map file to write, built from the corrected poses (with slam/pose)",
    )  # fmt: skip
    p.add_argument(
        "--tum", metavar="TRAJ.tum", help="corrected trajectory, TUM text (default MAP.tum)"
    )
    p.add_argument(
        "--backend", choices=BACKENDS, default="gtsam",
        help="estimator: gtsam (default; factor graph, robust least squares) or pf "
        "(particle filter, FastSLAM 2.0)",
    )  # fmt: skip
    p.add_argument(
        "--particles", type=options.bounded_int(2, 10**6), metavar="N",
        help="particles of --backend pf (default 1000)",
    )  # fmt: skip
    p.add_argument(
        "--seed", type=options.bounded_int(0, 2**63 - 1), metavar="N",
        help="seed of --backend pf's draws (default 0; same data and seed, same result)",
    )  # fmt: skip
    p.add_argument(
        "--png", metavar="MAP.png", type=options.image_output, help="also write a picture"
    )
    p.add_argument(
        "--walls", metavar="WALLS.geojson", help="also write the wall segments as GeoJSON"
    )
    p.add_argument(
        "--range-sigma", type=options.positive_float, metavar="M",
        help="std of one echo's range, m (default 0.002; with --noise estimated the start "
        "of its estimate)",
    )  # fmt: skip
    p.add_argument(
        "--noise", choices=NOISE, default=None,
        help="estimated (default with gtsam): the odometry's random walks and the range "
        "std are estimated from the residuals (variance components), starting from the "
        "values given; fixed (default and only choice with pf): used as given",
    )  # fmt: skip
    p.add_argument(
        "--odometry-translation", type=options.float_in(0.0, 1.0), metavar="M",
        help="odometry position random walk, m per sqrt(m) (default 0.002)",
    )  # fmt: skip
    p.add_argument(
        "--odometry-heading-deg", type=options.positive_float, metavar="DEG",
        help="odometry heading random walk, deg per sqrt(m) (default 1.0)",
    )  # fmt: skip
    p.add_argument(
        "--odometry-scale", type=options.float_in(0.0, 1.0), metavar="S",
        help="std of the wheel-scale error (default 0.02)",
    )  # fmt: skip
    add_max_memory_option(p)
    p.set_defaults(func=_slam)
