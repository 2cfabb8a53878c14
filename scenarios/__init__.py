"""Declarative scenario files for gwogm: frozen dataclasses, strict TOML loader, registry.

This package knows no physics (docs/design.md, "Stages"). Example::

    >>> import scenarios
    >>> s = scenarios.load("paper-fea-plate-v1")
    >>> s.excitation.frequency
    128000.0
"""

from ._loader import parse_override
from ._model import (
    Acquisition,
    Errors,
    Excitation,
    Mapping,
    Material,
    Noise,
    Plate,
    Robot,
    Scenario,
    Transducer,
    Weld,
)
from ._registry import builtin_ids, builtin_path, list_builtins, load, loads
from ._toml_out import to_dict, to_toml
from ._validate import EDGE_CLEARANCE
from .errors import ScenarioError, ScenarioWarning, UnknownScenarioError
from .geometry import Reflectors, plate_polygon, reflectors
from .outline_io import read_outline, write_dxf, write_stl
from .poses import robot_poses, sensor_positions

__all__ = [
    "EDGE_CLEARANCE",
    "Acquisition",
    "Errors",
    "Excitation",
    "Mapping",
    "Material",
    "Noise",
    "Plate",
    "Reflectors",
    "Robot",
    "Scenario",
    "ScenarioError",
    "ScenarioWarning",
    "Transducer",
    "UnknownScenarioError",
    "Weld",
    "builtin_ids",
    "builtin_path",
    "list_builtins",
    "load",
    "loads",
    "parse_override",
    "plate_polygon",
    "read_outline",
    "reflectors",
    "robot_poses",
    "sensor_positions",
    "to_dict",
    "to_toml",
    "write_dxf",
    "write_stl",
]
