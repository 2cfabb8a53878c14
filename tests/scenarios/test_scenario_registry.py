"""Registry, round trips and --set overrides."""

from __future__ import annotations

import tomllib
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely
from scenario_helpers import base_doc

import scenarios
from scenarios import ScenarioError, UnknownScenarioError
from scenarios._loader import parse_override
from scenarios.poses import sensor_positions

EXPECTED_IDS = [
    "l-plate-v1",
    "paper-fea-plate-v1",
    "paper-lab-plate-v1",
    "paper-lab-plate-v2",
    "paper-lab-plate-v3",
    "paper-weld-sweep-v1",
    "tank-floor-long-v1",
    "tank-floor-v1",
]
CONTRACT_TABLES = ["material", "plate", "transducer", "excitation", "acquisition", "noise", "robot"]


def test_the_builtins() -> None:
    assert scenarios.builtin_ids() == EXPECTED_IDS
    assert [sid for sid, _ in scenarios.list_builtins()] == EXPECTED_IDS
    assert all(title for _, title in scenarios.list_builtins())


@pytest.mark.parametrize("sid", scenarios.builtin_ids())
def test_builtin_loads_silently_with_sensors_on_plate(sid: str) -> None:
    """No warning, the id matches the file stem, and every sensor of every pose and
    arrangement is at least 1 mm inside the plate (checked here independently of the
    validator's own 0.1 mm clearance)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = scenarios.load(sid)
    assert s.id == sid
    assert s.description.strip()
    poly = scenarios.plate_polygon(s.plate).buffer(-1e-3)
    poses = scenarios.robot_poses(s.robot)
    arr = np.deg2rad(s.robot.arrangements_deg)
    for off in (s.transducer.generator, *s.transducer.receivers):
        pos = sensor_positions(poses, arr, off).reshape(-1, 2)
        assert shapely.contains_xy(poly, pos[:, 0], pos[:, 1]).all()


@pytest.mark.parametrize("sid", scenarios.builtin_ids())
def test_round_trip(sid: str) -> None:
    s = scenarios.load(sid)
    text = scenarios.to_toml(s)
    again = scenarios.loads(text)
    assert again == s
    assert scenarios.to_toml(again) == text
    doc = tomllib.loads(text)
    for table in CONTRACT_TABLES:
        assert table in doc
    assert '"""' in text or "\n" not in s.description  # multi-line text stays multi-line


def test_points_written_inline() -> None:
    text = scenarios.to_toml(scenarios.load("paper-fea-plate-v1"))
    assert "outline = [[0.0, 0.0], [1.2, 0.0], [1.2, 0.7], [0.9, 1.0], [0.0, 1.0]]" in text
    assert "holes = [[[0.5, 0.55], [0.7, 0.55], [0.7, 0.75], [0.5, 0.75]]]" in text
    assert max(len(line) for line in text.splitlines()[3:] if line != '"""') <= 100


def test_round_trip_of_awkward_strings() -> None:
    s = scenarios.load(
        "l-plate-v1", **{"title": 'quote " and back\\slash', "description": 'ends "\nwith\ttab"'}
    )
    assert scenarios.loads(scenarios.to_toml(s)) == s


def test_paper_facts_of_builtins() -> None:
    """Values the paper states (sections 3, 4.1, 4.2) and docs/design.md, "Paper facts"."""
    fea = scenarios.load("paper-fea-plate-v1")
    assert fea.excitation.frequency == 128e3 and fea.excitation.cycles == 4
    assert fea.transducer.wavelength == 0.025
    assert fea.robot.arrangements_deg == (0.0, 45.0, 90.0)
    hole = shapely.Polygon(fea.plate.holes[0])
    assert hole.area == pytest.approx(0.2 * 0.2)
    assert scenarios.reflectors(fea).kind.count("cut") == 1
    lab = scenarios.load("paper-lab-plate-v1")
    assert scenarios.plate_polygon(lab.plate).area == pytest.approx(2.0)
    assert lab.transducer.wavelength == 0.022
    assert lab.excitation.frequency == pytest.approx(3200 / 0.022, rel=1e-6)
    assert (lab.robot.step, lab.noise.snr_db, lab.mapping.echoes_per_direction) == (0.05, 30, 1)
    assert lab.acquisition.dead_zone > 0 and len(lab.welds) == 1
    sweep = scenarios.load("paper-weld-sweep-v1")
    assert sweep.acquisition.modes == ("SH0", "SH1")
    assert len(scenarios.robot_poses(sweep.robot)) == 1 and sweep.robot.arrangements_deg == (0,)
    # far-edge SH1 echo at 205 kHz (c_g ~ 2000 m/s) fits in the record
    far = sweep.plate.outline[1][0] - sweep.robot.path[0][0]
    assert 2 * far / 2000.0 < sweep.acquisition.duration
    tank = scenarios.load("tank-floor-v1")
    assert len(tank.welds) >= 2 and len(tank.plate.holes) == 1
    lp = scenarios.load("l-plate-v1")
    assert not scenarios.plate_polygon(lp.plate).equals(
        scenarios.plate_polygon(lp.plate).convex_hull
    )


def test_unknown_id_suggests() -> None:
    with pytest.raises(UnknownScenarioError) as info:
        scenarios.load("paper-lab-plate-v9")
    close = "did you mean paper-lab-plate-v3, paper-lab-plate-v2, paper-lab-plate-v1"
    assert close in str(info.value)
    with pytest.raises(UnknownScenarioError, match="did you mean l-plate-v1"):
        scenarios.load("l-plat-v1")
    with pytest.raises(UnknownScenarioError, match="built-in ids: l-plate-v1"):
        scenarios.load("zzzzzzzzzzzzzzzzzzzzzzz")


def test_overrides() -> None:
    s = scenarios.load("paper-lab-plate-v1", {"noise.snr_db": 36.0, "weld.0.width": 0.03})
    assert s.noise.snr_db == 36.0 and s.welds[0].width == 0.03
    t = scenarios.load("paper-lab-plate-v1", **{"robot.heading_deg": "along-path"})
    assert t.robot.heading_deg == "along-path"
    assert scenarios.load("paper-lab-plate-v1") != s  # overrides do not leak


@pytest.mark.parametrize(
    ("override", "key", "reason"),
    [
        ({"noise.snr": 30}, "noise.snr", "did you mean 'snr_db'"),
        ({"nosie.snr_db": 30}, "nosie.snr_db", "did you mean 'noise'"),
        ({"noise.snr_db": "loud"}, "noise.snr_db", "number"),
        ({"weld.5.width": 0.03}, "weld.5.width", "no element"),
        ({"noise.snr_db.x": 1}, "noise.snr_db.x", "not a table"),
        ({"excitation.frequency": -1.0}, "excitation.frequency", "positive"),
    ],
)
def test_bad_override(override: dict[str, Any], key: str, reason: str) -> None:
    with pytest.raises(ScenarioError) as info:
        scenarios.load("paper-lab-plate-v1", override)
    assert info.value.key == key
    assert reason in str(info.value)


def test_parse_override() -> None:
    assert parse_override("noise.snr_db=30") == ("noise.snr_db", 30)
    assert parse_override("robot.heading_deg=along-path") == ("robot.heading_deg", "along-path")
    assert parse_override("robot.path=[[0.5, 0.5]]") == ("robot.path", [[0.5, 0.5]])
    with pytest.raises(ScenarioError, match="key=value"):
        parse_override("noise.snr_db")


def test_path_and_id_both_work(write_doc: Any, tmp_path: Path) -> None:
    p = write_doc(base_doc())
    assert scenarios.load(p) == scenarios.load(str(p))
    assert scenarios.load(p).source == str(p)


def test_reflectors_have_plate_on_the_left() -> None:
    """For each boundary segment, a point just left of its midpoint is on the plate and a
    point just right of it is not (the orientation contract of scenarios.geometry)."""
    s = scenarios.load("paper-fea-plate-v1")
    r = scenarios.reflectors(s)
    poly = scenarios.plate_polygon(s.plate)
    assert list(r.id) == list(range(len(r)))
    assert sorted(set(r.kind)) == ["cut", "hole", "outer"]
    d = r.p1 - r.p0
    normal = np.column_stack([-d[:, 1], d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]
    mid = (r.p0 + r.p1) / 2
    left, right = mid + 1e-3 * normal, mid - 1e-3 * normal
    assert shapely.contains_xy(poly, left[:, 0], left[:, 1]).all()
    assert not shapely.contains_xy(poly, right[:, 0], right[:, 1]).any()
    cut = r.kind.index("cut")
    assert {tuple(r.p0[cut]), tuple(r.p1[cut])} == {(1.2, 0.7), (0.9, 1.0)}
