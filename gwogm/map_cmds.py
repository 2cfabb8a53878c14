"""``gwogm map``: dataset -> occupancy map (HDF5, optional PNG and ROS map_server map)."""

from __future__ import annotations

import argparse
import math
import os

__all__ = ["register"]


def _map(args: argparse.Namespace) -> int:
    import ogm

    ds = ogm.read_dataset(args.dataset)
    params = ogm.MappingParams.from_dataset(
        ds,
        resolution=args.resolution,
        threshold_db=args.threshold_db,
        echoes_per_direction=args.echoes_per_direction,
        z_max=args.z_max,
        beta=None if args.beta_deg is None else math.radians(args.beta_deg),
        shadowing=False if args.no_shadowing else None,
        resolve_overlaps=False if args.no_resolve else None,
    )
    m = ogm.build_map(ds, params)
    outputs = [args.output]
    try:
        ogm.write_map(m, args.output)
        if args.png is not None:
            outputs.append(args.png)
            ogm.write_png(m, args.png, truth=ds.truth)
        if args.ros_map is not None:
            outputs += [args.ros_map + ".pgm", args.ros_map + ".yaml"]
            ogm.write_ros_map(m, args.ros_map)
    except BaseException:
        for path in outputs:
            if os.path.exists(path):
                os.unlink(path)
        raise
    n = len(m.echoes)
    ny, nx = m.grid.shape
    print(f"{args.output}: {nx} x {ny} cells at {m.grid.resolution * 1000:g} mm, {n} echoes")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("map", help="build an occupancy grid map from a dataset")
    p.add_argument("dataset", metavar="DATA.h5", help="gwogm.dataset file (measured or simulated)")
    p.add_argument("-o", "--output", required=True, metavar="MAP.h5", help="map file to write")
    p.add_argument("--png", metavar="MAP.png", help="also write a picture of the map")
    p.add_argument(
        "--ros-map", metavar="PREFIX", help="also write PREFIX.pgm + PREFIX.yaml (map_server)"
    )
    p.add_argument("--resolution", type=float, metavar="M", help="cell size, m (default 0.001)")
    p.add_argument(
        "--threshold-db", type=float, metavar="DB", help="detection threshold, dB re reference"
    )
    p.add_argument("--echoes-per-direction", type=int, metavar="N", help="echoes kept (default 2)")
    p.add_argument("--z-max", type=float, metavar="M", help="largest trusted range, m (default 3)")
    p.add_argument(
        "--beta-deg", type=float, metavar="DEG", help="cone half-angle, deg (default: dataset)"
    )
    p.add_argument(
        "--no-shadowing",
        action="store_true",
        help="DESIGN 7's literal free rule: free sweeps pass through mapped reflectors",
    )
    p.add_argument(
        "--no-resolve",
        action="store_true",
        help="do not split merged echo pairs (ogm.matched); time each envelope peak as it is",
    )
    p.set_defaults(func=_map)
