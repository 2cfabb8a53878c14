"""The plate generator (scenarios.generate, issue 17 item 1).

Outside truths: the strict loader (scenarios.loads) and TOML writer for validity and the
round trip; shapely's own predicates, evaluated here afresh on the written coordinates,
for the geometry rules the generator states (docs/suite.md); the SHA-256 of the TOML of
three seeds, recorded when generator version 1 was frozen, for bit-identical output.
"""

from __future__ import annotations

import hashlib
import math
from collections import Counter

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

import scenarios
from scenarios import generate as gen

#: sha256 of ``generate(seed).toml`` for generator version 1 (a changed value means the
#: generator changed: bump GENERATOR_VERSION, never edit these in place).
FROZEN = {
    0: "028bdca1d4d4b3604b64d5eb6ec2348523a87dc5f9db846dc9699784a2880000",
    1: "ef05d6f1b4f8b475ac145886f1d2df29cb6451fb30ceb5fb6f0f54aff8c270d7",
    7: "479d071ba62a8a00b9c1c5b1607694e64bd289e0d7b099ba1a6751fae4842962",
}


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def test_same_seed_same_toml_bit_identical() -> None:
    for seed in (0, 1, 7, 123456):
        a, b = gen.generate(seed), gen.generate(seed)
        assert a.toml == b.toml
        assert a.features == b.features
    assert gen.generate(0).toml != gen.generate(1).toml


def test_frozen_version_1_hashes() -> None:
    assert gen.GENERATOR_VERSION == 1
    for seed, want in FROZEN.items():
        assert _sha(gen.generate(seed).toml) == want, f"seed {seed}: generator v1 changed"


def test_round_trip_through_toml() -> None:
    for seed in range(20):
        g = gen.generate(seed)
        back = scenarios.loads(g.toml)
        assert back == g.scenario
        assert scenarios.to_toml(back) == g.toml
        assert back.id == gen.plate_id(seed)


def test_negative_seed_is_refused() -> None:
    with pytest.raises(ValueError, match="non-negative"):
        gen.generate(-1)


def test_every_feature_family_appears_over_200_seeds() -> None:
    seen: Counter[str] = Counter()
    for seed in range(200):
        f = gen.generate(seed).features
        seen["outline:" + f["outline"]] += 1
        seen["path:" + f["path"]] += 1
        seen[f"welds:{f['welds']}"] += 1
        seen[f"holes:{len(f['holes'])}"] += 1
        seen["template:" + f["template"]] += 1
        for h in f["holes"]:
            seen["hole:" + h] += 1
        seen["cut"] += f["cut"]
        seen["errors"] += f["errors"]
    want = (
        [f"outline:{k}" for k in gen.OUTLINE_KINDS]
        + [f"path:{k}" for k in gen.PATH_KINDS]
        + [f"hole:{k}" for k in gen.HOLE_KINDS]
        + ["welds:0", "welds:1", "welds:2", "holes:0", "holes:3", "cut", "errors"]
        + ["template:emat25", "template:emat22"]
    )
    for key in want:
        assert seen[key] >= 5, f"{key} appears {seen[key]} times in 200 seeds"


def _check_geometry(g: gen.GeneratedPlate) -> None:
    """The stated rules, checked with shapely on the scenario as read back."""
    s = scenarios.loads(g.toml)
    outer = Polygon(s.plate.outline)
    holes = [Polygon(h) for h in s.plate.holes]
    assert outer.is_valid and all(h.is_valid for h in holes)
    eps = 1e-6
    for i, h in enumerate(holes):  # inside, at the clearance, and apart
        assert outer.contains(h)
        assert outer.exterior.distance(h) >= gen.HOLE_CLEARANCE - eps
        for other in holes[:i]:
            assert h.distance(other) >= gen.HOLE_GAP - eps
    plate = Polygon(s.plate.outline, list(s.plate.holes))
    lines = []
    for w in s.welds:  # a straight chord from edge to edge, off the holes and apart
        line = LineString(w.path)
        assert len(w.path) == 2 and line.length >= gen.WELD_MIN_LENGTH - eps
        for end in w.path:
            assert outer.exterior.distance(Point(end)) < 1e-9
        assert plate.buffer(1e-9).covers(line)
        assert all(line.distance(h) >= gen.WELD_HOLE_GAP - eps for h in holes)
        assert all(line.distance(o) >= gen.WELD_GAP - eps for o in lines)
        assert 0.75e-3 <= w.root_height <= 1.25e-3 and 1.5e-3 <= w.cap_height <= 2.5e-3
        lines.append(line)
    poses = scenarios.robot_poses(s.robot)
    assert 2 <= len(poses) <= gen.MAX_POSES
    assert 0.02 - eps <= s.robot.step <= 0.05 + eps
    path = LineString(s.robot.path)
    clearance = max(
        gen.PATH_CLEARANCE, s.acquisition.dead_zone * s.material.shear_velocity / 2 + 0.03
    )
    assert plate.boundary.distance(path) >= clearance - eps  # every point of the path
    assert plate.contains(path)
    pts = shapely.points(poses[:, 0], poses[:, 1])
    assert shapely.contains(plate, pts).all()
    for off in (s.transducer.generator, *s.transducer.receivers):  # sensors on the plate
        sp = scenarios.sensor_positions(poses, np.deg2rad(s.robot.arrangements_deg), off)
        sp = sp.reshape(-1, 2)
        assert shapely.contains_xy(plate, sp[:, 0], sp[:, 1]).all()
    covered = path.buffer(gen.COVER_RADIUS).intersection(plate).area / plate.area
    assert covered >= gen.MIN_COVERAGE - 1e-9
    # the record holds every first-order echo: 2 x the outline's diagonal at c_T
    x0, y0, x1, y1 = outer.bounds
    assert s.acquisition.duration >= 2 * math.hypot(x1 - x0, y1 - y0) / 3200.0
    assert len(g.features["holes"]) == len(holes) and g.features["welds"] == len(s.welds)
    assert g.features["n_poses"] == len(poses)
    assert g.features["cut"] == bool(s.plate.cut_edges)


@settings(
    max_examples=1000,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(st.integers(min_value=0, max_value=2**32 - 1))
def test_no_invalid_geometry(seed: int) -> None:
    _check_geometry(gen.generate(seed))
