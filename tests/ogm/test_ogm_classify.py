"""One occupied/free/unknown rule (ogm.grid.classify) for the PNG, the ROS map and eval.

Outside truth: nav2 map_saver's trinary rule, occupied when p >= 0.65, free when
p <= 0.25, unknown between, with p = 1 / (1 + exp(-l)); a cell exactly on a threshold
counts, also after its log-odds were stored as float32 in a map file.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from eval.map_scores import classify as eval_classify
from ogm.errors import MappingInputError
from ogm.grid import FREE_P, OCCUPIED_P, classify, occupancy_masks


def _logit(p: float) -> float:
    return math.log(p / (1 - p))


def test_nav2_thresholds() -> None:
    assert (OCCUPIED_P, FREE_P) == (0.65, 0.25)
    p = np.array([0.99, 0.66, 0.64, 0.5, 0.26, 0.24, 0.01])
    assert classify(np.log(p / (1 - p))).tolist() == [1, 1, -1, -1, -1, 0, 0]


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_a_cell_on_a_threshold_counts(dtype: type) -> None:
    lo = np.array([_logit(0.65), _logit(0.25)], dtype=dtype)
    assert classify(lo).tolist() == [1, 0]
    # just beyond the slack of the comparison, on the unknown side
    beyond = np.array([_logit(0.65) - 1e-6, _logit(0.25) + 1e-6], dtype=dtype)
    assert classify(beyond).tolist() == [-1, -1]


def test_other_thresholds_and_their_order() -> None:
    lo = np.array([_logit(0.8), _logit(0.7), _logit(0.1)])
    assert classify(lo, occupied=0.75, free=0.15).tolist() == [1, -1, 0]
    with pytest.raises(MappingInputError, match="0 < free < occupied < 1"):
        occupancy_masks(lo, occupied=0.2, free=0.3)


def test_eval_scores_classify_the_same_cells() -> None:
    rng = np.random.default_rng(3)
    lo = rng.normal(0.0, 1.5, (40, 50)).astype(np.float32)
    lo[0, :4] = [_logit(0.65), _logit(0.25), 0.0, np.float32(_logit(0.65))]
    occ, free = eval_classify(lo)
    cls = classify(lo)
    assert np.array_equal(occ, cls == 1) and np.array_equal(free, cls == 0)
