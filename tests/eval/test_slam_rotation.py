"""eval.slam_rotation's alignment angle against a known rotation (closed form)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eval.slam_rotation import alignment_angle


def test_a_known_rotation_and_shift_is_recovered() -> None:
    rng = np.random.default_rng(0)
    true = np.column_stack([rng.uniform(0, 2, 50), rng.uniform(0, 1, 50), np.zeros(50)])
    a = math.radians(0.4)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    est = true.copy()
    est[:, :2] = (true[:, :2] - [0.3, 0.2]) @ rot.T + [0.31, 0.18]  # turned about a point
    assert alignment_angle(est, true) == pytest.approx(a, abs=1e-12)
    assert alignment_angle(true, true) == 0.0
