"""``gwogm map``: dataset -> occupancy map (HDF5, optional PNG, ROS map_server map and
vector walls as GeoJSON / DXF)."""

from __future__ import annotations

import argparse
import math

from gwcore.outputs import OutputSet

from . import options
from .simulate_cmds import add_max_memory_option


def _echoes_per_direction(text: str) -> int:
    """``--echoes-per-direction``: an integer in 1..MAX_ECHOES_PER_DIRECTION. ogm is
    imported here, when the option is parsed, not when the parser is built: every other
    command (``gwogm simulate`` first) would otherwise pay for importing the mapper."""
    from ogm.params import MAX_ECHOES_PER_DIRECTION

    return options.bounded_int(1, MAX_ECHOES_PER_DIRECTION)(text)


__all__ = ["register"]


def _map(args: argparse.Namespace) -> int:
    import ogm
    from gwcore.resources import check_memory
    from ogm.budget import map_memory
    from ogm.wall_files import write_walls_dxf, write_walls_geojson
    from ogm.walls import Walls

    dataset = options.input_file(args.dataset, what="dataset")
    with OutputSet(inputs=[dataset]) as out:
        staged_map = out.file(args.output, "-o")
        staged_png = None if args.png is None else out.file(args.png, "--png")
        staged_geojson = None if args.walls is None else out.file(args.walls, "--walls")
        staged_dxf = None if args.walls_dxf is None else out.file(args.walls_dxf, "--walls-dxf")
        staged_ros = None
        if args.ros_map is not None:
            pgm = out.file(args.ros_map + ".pgm", "--ros-map")
            out.file(args.ros_map + ".yaml", "--ros-map")
            staged_ros = str(pgm)[: -len(".pgm")]
        ds = ogm.read_dataset(dataset)
        params = ogm.MappingParams.from_dataset(
            ds,
            resolution=args.resolution,
            threshold_db=args.threshold_db,
            echoes_per_direction=args.echoes_per_direction,
            z_max=args.z_max,
            beta=None if args.beta_deg is None else math.radians(args.beta_deg),
            shadowing=False if args.no_shadowing else None,
            resolve_overlaps=False if args.no_resolve else None,
            extent=args.extent,
            model=args.model,
        )
        check_memory(map_memory(ds, params), args.max_memory, f"mapping {dataset}")
        m = ogm.build_map(ds, params)
        ogm.write_map(m, staged_map)
        if staged_png is not None:
            ogm.write_png(m, staged_png)
        if staged_ros is not None:
            ogm.write_ros_map(m, staged_ros)
        walls = m.walls if m.walls is not None else Walls.empty()
        if staged_geojson is not None:
            write_walls_geojson(walls, staged_geojson)
        if staged_dxf is not None:
            write_walls_dxf(walls, staged_dxf)
    n = len(m.echoes)
    ny, nx = m.grid.shape
    nw = 0 if m.walls is None else len(m.walls)
    print(
        f"{args.output}: {nx} x {ny} cells at {m.grid.resolution * 1000:g} mm, {n} echoes, "
        f"{nw} walls"
    )
    print(f"echo labels: {label_summary(m.echoes.label)}")
    return 0


def label_summary(labels: object) -> str:
    """``"wall 812, multiple 256, ..."``: the count of each echo label (docs/mapping.md 2b)."""
    import numpy as np

    from ogm.echo_labels import LABEL_NAMES

    values, counts = np.unique(np.asarray(labels), return_counts=True)
    return ", ".join(
        f"{LABEL_NAMES.get(int(v), str(v))} {c}" for v, c in zip(values, counts, strict=True)
    )


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("map", help="build an occupancy grid map from a dataset")
    p.add_argument("dataset", metavar="DATA.h5", help="gwogm.dataset file (measured or simulated)")
    p.add_argument("-o", "--output", required=True, metavar="MAP.h5", help="map file to write")
    p.add_argument(
        "--png", metavar="MAP.png", type=options.image_output, help="also write a picture"
    )
    p.add_argument(
        "--ros-map", metavar="PREFIX", help="also write PREFIX.pgm + PREFIX.yaml (map_server)"
    )
    p.add_argument(
        "--walls", metavar="WALLS.geojson", help="also write the wall segments as GeoJSON"
    )
    p.add_argument("--walls-dxf", metavar="WALLS.dxf", help="also write the wall segments as DXF")
    p.add_argument(
        "--resolution",
        type=options.positive_float,
        metavar="M",
        help="cell size, m (default 0.001)",
    )
    p.add_argument(
        "--threshold-db",
        type=options.finite_float,
        metavar="DB",
        help="detection threshold, dB re reference",
    )
    p.add_argument(
        "--echoes-per-direction",
        type=_echoes_per_direction,
        metavar="N",
        help="echoes kept per direction, 1 to ogm.params.MAX_ECHOES_PER_DIRECTION (default 2)",
    )
    p.add_argument(
        "--z-max",
        type=options.positive_float,
        metavar="M",
        help="largest trusted range, m (default 3)",
    )
    p.add_argument(
        "--beta-deg",
        type=options.float_in(0.0, 90.0),
        metavar="DEG",
        help="cone half-angle, deg, in (0, 90] (default: dataset)",
    )
    p.add_argument(
        "--extent",
        type=options.extent,
        metavar="X0,Y0,X1,Y1",
        help="grid extent, m (write --extent=X0,... when X0 is negative); default: automatic "
        "(docs/mapping.md, section 3)",
    )
    p.add_argument(
        "--no-shadowing",
        action="store_true",
        help="the free rule without shadowing (docs/mapping.md, section 2): free sweeps pass "
        "through mapped reflectors",
    )
    p.add_argument(
        "--no-resolve",
        action="store_true",
        help="do not split merged echo pairs (ogm.matched); time each envelope peak as it is",
    )
    options.add_model_option(p)
    add_max_memory_option(p)
    p.set_defaults(func=_map)
