"""The dask executor against the serial run: results independent of workers
(docs/design.md, "Determinism").

Outside truth: the serial in-process run (``workers=1``) of the same scenario and seed.
A 2-worker LocalCluster must give the same bytes in every A-scan and the same truth
table, whatever worker ran which pose and in whatever order they finished.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
from simcases import rectangle

pytest.importorskip("distributed")

from gwsim.executors import DaskBackend, make_executor, scenario_token  # noqa: E402
from gwsim.simulate import PoseResult, PoseSimulator, simulate_dataset  # noqa: E402

#: 11 poses along 0.5 m, order 2, a 1 ms record: a few seconds serially.
SCENARIO = rectangle(order=2, duration=1.0e-3, snr=30.0, path="[[0.4, 0.5], [0.9, 0.5]]")


def _read(path: Path) -> tuple[bytes, dict[str, list[object]]]:
    with h5py.File(path, "r") as f:
        ascan = np.ascontiguousarray(f["ascan"][...])
        assert ascan.dtype == np.float32
        arr = {k: f["truth/arrivals"][k][...].tolist() for k in f["truth/arrivals"]}
    return ascan.tobytes(), arr


def test_dask_local_cluster_matches_serial_byte_for_byte(tmp_path: Path) -> None:
    serial = simulate_dataset(SCENARIO, tmp_path / "s.h5", seed=7, workers=1, progress=False)
    dask = simulate_dataset(
        SCENARIO, tmp_path / "d.h5", seed=7, workers=2, progress=False, executor="dask"
    )
    a_s, t_s = _read(serial)
    a_d, t_d = _read(dask)
    assert len(a_s) == 11 * 1 * 2 * 10_000 * 4  # poses x arrangements x receivers x time
    assert a_d == a_s
    assert t_d == t_s


def test_dask_backend_results_come_in_task_order_with_one_simulator_per_worker() -> None:
    """Tasks given out of pose order come back in the given order, each equal to the
    in-process PoseSimulator's result; every worker process built one simulator."""
    distributed = pytest.importorskip("distributed")
    tasks = [(4, 1), (0, 1), (9, 1), (2, 5)]
    local = PoseSimulator(SCENARIO)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        got = list(DaskBackend(client=client).map_poses(local, tasks))
        token = scenario_token(SCENARIO)
        cached = client.run(lambda: list(__import__("gwsim.executors").executors._SIMS))
    assert [r.index for r in got] == [i for i, _ in tasks]
    for r, (i, seed) in zip(got, tasks, strict=True):
        assert r.ascan.tobytes() == local.run_pose(i, seed).ascan.tobytes()
    assert all(keys in ([], [token]) for keys in cached.values())
    assert any(keys == [token] for keys in cached.values())


def test_dask_backend_empty_task_list_starts_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    """No task, no cluster: neither a client is made nor the runner asked for a pose."""
    from gwsim import executors

    def no_cluster(**kwargs: object) -> None:
        raise AssertionError("no cluster for no task")

    monkeypatch.setattr(executors, "dask_client", no_cluster)

    class Refuses:
        scenario = SCENARIO

        def run_pose(self, index: int, seed: int) -> PoseResult:
            raise AssertionError("no pose to run")

    backend = make_executor("dask", workers=2)
    assert isinstance(backend, DaskBackend)
    assert list(backend.map_poses(Refuses(), [])) == []


def test_dask_map_keeps_item_order() -> None:
    """Independent jobs (a study's grid points) come back in the order given."""
    import math

    from gwsim.executors import dask_map

    items = [9, 2, 7, 0, 5, 1]
    assert list(dask_map(math.factorial, items, workers=2)) == [math.factorial(i) for i in items]
