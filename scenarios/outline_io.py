"""Plate outlines from CAD files, and the plate exported as DXF and STL.

Reading (``plate.outline_file``):

- DXF and SVG through :func:`trimesh.load_path`: of the closed polygons in the file the
  largest is the outline and every other one must lie inside it; those are holes.
- STL, OBJ and PLY meshes through :func:`trimesh.load`: the mesh is sliced at
  mid-thickness (the plane ``z = (z_min + z_max) / 2``) and the section is read as above.

Coordinates are read as metres, whatever unit metadata the file carries: units are never
guessed (docs/design.md, "Units"), and trimesh reads a DXF's ``$LUNITS`` (a display format)
as a unit, so that metadata is not trustworthy either. Scale the drawing to metres.

Writing (``gwogm scenario export``): :func:`write_dxf` writes the outline and holes as
closed polylines; :func:`write_stl` writes the plate extruded from ``z = 0`` to
``z = plate.thickness`` as a watertight mesh. Both writes are atomic (a temporary file in
the target folder, then :func:`os.replace`), so a failed export leaves no file behind.

trimesh is imported inside the functions: only scenarios that use files need it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import Polygon

from gwcore.atomic import atomic_path

from ._model import Ring, Scenario
from .errors import ScenarioError
from .geometry import plate_polygon

__all__ = [
    "MESH_SUFFIXES",
    "atomic_write",
    "PATH_SUFFIXES",
    "dxf_text",
    "read_outline",
    "stl_bytes",
    "write_dxf",
    "write_stl",
]

#: Outline formats read as 2D drawings.
PATH_SUFFIXES = (".dxf", ".svg")
#: Outline formats read as 3D meshes and sliced at mid-thickness.
MESH_SUFFIXES = (".stl", ".obj", ".ply")
_KEY = "plate.outline_file"


def _ring(coords: Any) -> Ring:
    """A shapely ring as a tuple of points without the closing repeat."""
    pts = [(float(x), float(y)) for x, y in np.asarray(coords)[:, :2]]
    if len(pts) > 1 and pts[0] == pts[-1]:
        pts = pts[:-1]
    return tuple(pts)


def _load_path2d(path: Path, src: str) -> Any:
    import trimesh

    suffix = path.suffix.lower()
    try:  # open the file here so it is closed again (trimesh leaves it open)
        with open(path, "rb") as f:
            if suffix in PATH_SUFFIXES:
                return trimesh.load_path(f, file_type=suffix[1:])
            mesh = trimesh.load(f, file_type=suffix[1:], force="mesh")
    except Exception as e:  # trimesh raises many types on malformed files
        raise ScenarioError(src, _KEY, f"cannot read {path}: {type(e).__name__}: {e}") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ScenarioError(src, _KEY, f"{path} holds no mesh faces")
    z_mid = float(np.mean(mesh.bounds[:, 2]))
    section = mesh.section(plane_origin=[0.0, 0.0, z_mid], plane_normal=[0.0, 0.0, 1.0])
    if section is None:
        raise ScenarioError(src, _KEY, f"{path}: the mid-thickness section is empty")
    # Map the plane z = z_mid onto z = 0 without rotating, so x and y stay world x and y.
    to_2d = np.eye(4)
    to_2d[2, 3] = -z_mid
    planar, _ = section.to_2D(to_2D=to_2d)
    return planar


def read_outline(path: Path, *, src: str) -> tuple[Ring, tuple[Ring, ...]]:
    """Read a plate outline and its holes from a DXF, SVG, STL, OBJ or PLY file.

    Parameters
    ----------
    path : Path
        The file; coordinates are taken as metres.
    src : str
        The scenario file that names it, for error messages.

    Returns
    -------
    outline : tuple of (x, y), m
        The largest closed polygon's exterior, not closed (no repeated point).
    holes : tuple of rings, m
        Every other closed polygon (all must lie inside the outline), plus the interiors
        of the outline polygon itself.

    Raises
    ------
    ScenarioError
        The file does not exist, has an unsupported suffix, cannot be parsed, holds no
        closed outline, or holds a closed polygon outside the outline.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in PATH_SUFFIXES + MESH_SUFFIXES:
        known = ", ".join(PATH_SUFFIXES + MESH_SUFFIXES)
        raise ScenarioError(src, _KEY, f"unsupported file type {suffix!r} for {path}; use {known}")
    if not path.is_file():
        raise ScenarioError(src, _KEY, f"outline file {path} does not exist")
    p2d = _load_path2d(path, src)
    try:
        polys: list[Polygon] = [p for p in p2d.polygons_closed if p is not None and p.area > 0]
    except Exception as e:
        raise ScenarioError(src, _KEY, f"cannot read {path}: {type(e).__name__}: {e}") from None
    if not polys:
        raise ScenarioError(src, _KEY, f"{path} holds no closed outline")
    polys.sort(key=lambda p: p.area, reverse=True)
    outer, others = polys[0], polys[1:]
    filled = Polygon(outer.exterior)
    holes = [_ring(r.coords) for r in outer.interiors]
    for p in others:
        if not filled.contains(p):
            c = p.representative_point()
            raise ScenarioError(
                src,
                _KEY,
                f"{path}: a closed polygon near ({c.x:.3g}, {c.y:.3g}) m lies outside the "
                "largest one (the outline); only holes may accompany it",
            )
        holes.append(_ring(p.exterior.coords))
    return _ring(outer.exterior.coords), tuple(holes)


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder."""
    with atomic_path(path, suffix=".tmp") as tmp:
        Path(tmp).write_bytes(data)


def dxf_text(scenario: Scenario) -> str:
    """The plate outline and holes as DXF text (closed polylines, metres)."""
    import trimesh

    drawing = trimesh.load_path(plate_polygon(scenario.plate))
    return str(drawing.export(file_type="dxf"))


def stl_bytes(scenario: Scenario) -> bytes:
    """The plate extruded from z = 0 to its thickness as binary STL (metres).

    Raises
    ------
    ScenarioError
        If the extruded mesh is not watertight (it always should be for a valid plate).
    """
    import trimesh.creation

    mesh = trimesh.creation.extrude_polygon(
        plate_polygon(scenario.plate), height=scenario.plate.thickness
    )
    if not mesh.is_watertight:
        raise ScenarioError(scenario.source, "plate", "the extruded plate mesh is not watertight")
    data = mesh.export(file_type="stl")
    assert isinstance(data, bytes)  # binary STL
    return data


def write_dxf(scenario: Scenario, path: Path) -> None:
    """Write the plate outline and holes to ``path`` as DXF, atomically."""
    atomic_write(Path(path), dxf_text(scenario).encode("utf-8"))


def write_stl(scenario: Scenario, path: Path) -> None:
    """Write the plate extruded to its thickness to ``path`` as watertight STL, atomically."""
    atomic_write(Path(path), stl_bytes(scenario))
