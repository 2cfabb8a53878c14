"""The executor interface (gwsim.executors): results in task order, chosen by name.

Outside truth: the in-process PoseSimulator's own result for each (pose, seed); a pool
of two processes must return the same bytes, in the order the tasks were given.
"""

from __future__ import annotations

import numpy as np
import pytest
from simcases import rectangle

from gwsim.errors import SimulationInputError
from gwsim.executors import EXECUTORS, ProcessPoolBackend, make_executor
from gwsim.simulate import PoseSimulator

#: 6 poses along 0.25 m, order 1, a 0.5 ms record: well under a second per pose.
SCENARIO = rectangle(order=1, duration=0.5e-3, snr=30.0, path="[[0.4, 0.5], [0.65, 0.5]]")


def test_process_pool_yields_in_task_order_the_serial_bytes() -> None:
    local = PoseSimulator(SCENARIO)
    tasks = [(4, 1), (0, 1), (5, 3), (2, 1)]
    got = list(ProcessPoolBackend(2).map_poses(local, tasks))
    assert [r.index for r in got] == [i for i, _ in tasks]
    for r, (i, seed) in zip(got, tasks, strict=True):
        want = local.run_pose(i, seed)
        assert r.chunk is not None  # compressed in the worker
        assert r.chunk == want.encoded().chunk
        assert {k: v.tolist() for k, v in r.arrivals.items()} == {
            k: v.tolist() for k, v in want.arrivals.items()
        }


def test_one_worker_runs_in_this_process_unencoded() -> None:
    local = PoseSimulator(SCENARIO)
    [r] = ProcessPoolBackend(1).map_poses(local, [(3, 2)])
    assert r.chunk is None
    assert np.array_equal(r.ascan, local.run_pose(3, 2).ascan)


def test_executors_by_name() -> None:
    assert set(EXECUTORS) == {"process", "dask"}
    for name, cls in EXECUTORS.items():
        assert type(make_executor(name, workers=2)) is cls
    with pytest.raises(SimulationInputError, match="'threads'"):
        make_executor("threads", workers=2)
