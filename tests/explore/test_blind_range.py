"""The sensor's blind zone, the reason for ``SessionParams.blind_range`` (0.15 m).

Outside truth: the geometry. One pose of the FEA plate's sensor on a plain plate
(tests/explore/explore_cases.py, ``small``) at a distance d in front of the left edge;
the backward beam of arrangement 0 faces that edge at normal incidence, so an echo at
range d is the edge's. Nearer than about 0.12 m the edge's echo merges with the direct
signal and the transducers' ring-down: it is missed, or reported centimetres short
(0.065 m for an edge 0.105 m away). From 0.12 m on it is heard within 3 mm. The default
blind range keeps 3 cm of margin beyond the last displaced echo."""

from __future__ import annotations

import numpy as np
import pytest
from explore_cases import small

from explore import SessionParams
from gwcore.measurement import measurements_dataset
from gwsim.sensor import Sensor
from ogm.echoes import extract_echoes
from ogm.params import MappingParams


@pytest.fixture(scope="module")
def sensor() -> Sensor:
    return Sensor(small(), seed=0)


def _edge_ranges(sensor: Sensor, d: float) -> np.ndarray:
    m = sensor.measure(np.array([d, 0.2, 0.0]))
    ds = measurements_dataset(sensor.header, [m])
    e = extract_echoes(ds, MappingParams.from_dataset(ds))
    return np.asarray(e.range[(e.arrangement == 0) & (e.direction < 0)])


@pytest.mark.parametrize("d", [0.08, 0.10, 0.105, 0.115])
def test_an_edge_inside_the_blind_zone_is_not_heard_where_it_is(sensor: Sensor, d: float) -> None:
    r = _edge_ranges(sensor, d)
    assert not (np.abs(r - d) < 0.005).any(), r


@pytest.mark.parametrize("d", [0.12, 0.15, 0.2])
def test_an_edge_beyond_it_is_heard_at_its_range(sensor: Sensor, d: float) -> None:
    r = _edge_ranges(sensor, d)
    assert (np.abs(r - d) < 0.003).any(), r
    assert SessionParams().blind_range is not None and d >= SessionParams().blind_range - 0.03
