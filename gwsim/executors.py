"""Executors of pose simulations: a local process pool or dask.distributed, one interface.

:func:`gwsim.simulate_dataset` picks one by name (:func:`make_executor`, names in
:data:`EXECUTORS`) and streams ``executor.map_poses(simulator, tasks)`` into the file:

- ``"process"`` (:class:`ProcessPoolBackend`): a local pool of forked (or spawned)
  processes; with one worker or one task, the poses run in this process.
- ``"dask"`` (:class:`DaskBackend`, optional extra ``[dask]``): a LocalCluster of
  ``workers`` processes, a running scheduler, or a client given by the caller.

Both build one simulator per worker process from the scenario, the first time it is
needed (``type(runner)(runner.scenario)``, so this module never imports the simulator),
keep a bounded number of tasks in flight, so memory does not grow with the number of
poses, and yield the results in task order, so the file writer can stream them. Output
is bit-identical to the serial run for any executor and worker count: pose i draws its
noise from ``SeedSequence(seed, spawn_key=(i,))`` wherever it runs. :func:`dask_map`
does the same for any independent jobs (the grid points of a study).

>>> import scenarios                                                   # doctest: +SKIP
>>> from gwsim import simulate_dataset                                 # doctest: +SKIP
>>> simulate_dataset(scenarios.load("paper-fea-plate-v1"), "d.h5",     # doctest: +SKIP
...                  executor="dask", workers=2)                       # LocalCluster
>>> simulate_dataset(s, "d.h5", executor="dask",                       # doctest: +SKIP
...                  scheduler="tcp://10.0.0.5:8786")                  # running cluster
"""

from __future__ import annotations

import hashlib
import multiprocessing as mp
import threading
from abc import ABC, abstractmethod
from collections import OrderedDict, deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any, Protocol, Self, TypeVar

import scenarios
from scenarios import Scenario

from .errors import SimulationInputError

__all__ = [
    "EXECUTORS",
    "DaskBackend",
    "Executor",
    "PoseRunner",
    "ProcessPoolBackend",
    "Task",
    "dask_client",
    "dask_map",
    "make_executor",
    "scenario_token",
]

T = TypeVar("T")
R = TypeVar("R")

#: One pose to simulate: (pose index, seed).
Task = tuple[int, int]

#: Simulators kept per dask worker process (a study sends one scenario after another).
_CACHE_SIZE = 4
#: Dask tasks kept in flight per worker thread: enough to hide scheduling latency, few
#: enough that finished A-scans waiting for an earlier pose stay a bounded amount of memory.
_IN_FLIGHT_PER_THREAD = 4
#: Poses per dask task at most (a task should be much longer than dask's ~1 ms overhead).
_MAX_BATCH = 8


class Transferable(Protocol):
    """A pose result that can make itself cheaper to send between processes."""

    def encoded(self) -> Self:
        """The same result, with the A-scans compressed in the worker."""
        ...


_Out = TypeVar("_Out", bound=Transferable, covariant=True)
_Res = TypeVar("_Res", bound=Transferable)


class PoseRunner(Protocol[_Out]):
    """What an executor runs: the poses of one scenario (:class:`gwsim.simulate.PoseSimulator`).

    Worker processes build their own runner with ``type(runner)(runner.scenario)``: the
    class must be importable by them and constructible from the scenario alone.
    """

    @property
    def scenario(self) -> Scenario:
        """The scenario whose poses are run."""
        ...

    def run_pose(self, index: int, seed: int) -> _Out:
        """The result of pose ``index`` with the noise of ``seed``."""
        ...


class Executor(ABC):
    """Runs the poses of a scenario somewhere and yields the results in task order."""

    @abstractmethod
    def map_poses(self, runner: PoseRunner[_Res], tasks: Sequence[Task]) -> Iterator[_Res]:
        """``runner.run_pose(i, seed)`` for every ``(i, seed)`` of ``tasks``, in that order.

        ``runner`` itself serves the poses run in this process; other processes build
        their own copy from ``runner.scenario``.
        """


def _serial(runner: PoseRunner[_Res], tasks: Sequence[Task]) -> Iterator[_Res]:
    """The poses one after the other in this process."""
    for index, seed in tasks:
        yield runner.run_pose(index, seed)


# ---- process pool ----------------------------------------------------------------------
#: The simulator of a pool worker process, built by its initializer.
_WORKER: Any = None


def _init_worker(build: Callable[[Scenario], Any], scenario: Scenario) -> None:
    global _WORKER
    _WORKER = build(scenario)


def _work(task: Task) -> Any:
    """Pool worker side: one pose, its A-scans compressed here (in parallel)."""
    assert _WORKER is not None
    return _WORKER.run_pose(*task).encoded()


class ProcessPoolBackend(Executor):
    """A local pool of ``workers`` processes (fork where available, else spawn).

    ``concurrent.futures`` rather than ``multiprocessing.Pool``: a worker that dies
    raises ``BrokenProcessPool`` here instead of leaving the run waiting forever. At most
    ``2 workers + 2`` poses are in flight, which bounds memory whatever the writer's speed.
    """

    def __init__(self, workers: int) -> None:
        self.workers = int(workers)

    def map_poses(self, runner: PoseRunner[_Res], tasks: Sequence[Task]) -> Iterator[_Res]:
        if self.workers <= 1 or len(tasks) <= 1:
            yield from _serial(runner, tasks)
            return
        method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
        window = 2 * self.workers + 2
        with ProcessPoolExecutor(
            self.workers,
            mp_context=mp.get_context(method),
            initializer=_init_worker,
            initargs=(type(runner), runner.scenario),
        ) as pool:
            pending: deque[Future[_Res]] = deque()
            for task in tasks:
                pending.append(pool.submit(_work, task))
                if len(pending) >= window:
                    yield pending.popleft().result()
            while pending:
                yield pending.popleft().result()


# ---- dask ------------------------------------------------------------------------------
_SIMS: OrderedDict[str, Any] = OrderedDict()
_SIMS_LOCK = threading.Lock()


def scenario_token(scenario: Scenario) -> str:
    """Content hash of the resolved scenario: the key of the per-worker simulator cache."""
    text = scenarios.to_toml(scenario)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _simulator(token: str, build: Callable[[Scenario], Any], scenario: Scenario) -> Any:
    """The dask worker process's simulator for ``scenario``, built on first use."""
    with _SIMS_LOCK:  # a worker with several threads builds it once
        sim = _SIMS.get(token)
        if sim is None:
            sim = build(scenario)
            _SIMS[token] = sim
            while len(_SIMS) > _CACHE_SIZE:
                _SIMS.popitem(last=False)
        else:
            _SIMS.move_to_end(token)
        return sim


def _run_batch(
    token: str, build: Callable[[Scenario], Any], scenario: Scenario, batch: Sequence[Task]
) -> list[Any]:
    """Dask worker side: simulate the poses of one task."""
    sim = _simulator(token, build, scenario)
    return [sim.run_pose(i, seed) for i, seed in batch]


def _import_distributed() -> Any:
    try:
        import distributed
    except ImportError as e:  # pragma: no cover - depends on the installation
        raise SimulationInputError(
            "executor 'dask' needs dask.distributed: pip install 'gwogm[dask]'"
        ) from e
    return distributed


@contextmanager
def dask_client(*, workers: int = 1, scheduler: str | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: to ``scheduler``, or to a new LocalCluster.

    Without ``scheduler`` a LocalCluster of ``workers`` processes with one thread each
    starts, and is closed on exit; with one, only the client connects and closes.
    """
    distributed = _import_distributed()
    cluster = None
    if scheduler is None:
        cluster = distributed.LocalCluster(
            n_workers=max(1, int(workers)),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=40,  # logging.ERROR
        )
        client = distributed.Client(cluster)
    else:
        try:
            client = distributed.Client(scheduler, timeout="30s")
        except OSError as e:
            raise SimulationInputError(
                f"scheduler {scheduler!r}: cannot reach a dask scheduler there ({e})"
            ) from None
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


class DaskBackend(Executor):
    """dask.distributed: a running ``client``, a ``scheduler`` address, or a LocalCluster.

    Parameters
    ----------
    workers : int
        Worker processes of the LocalCluster started when neither ``client`` nor
        ``scheduler`` is given (one thread each).
    scheduler : str, optional
        Address of a running scheduler, e.g. ``"tcp://10.0.0.5:8786"``.
    client : distributed.Client, optional
        A client to use as it is (not closed here).

    Notes
    -----
    The scenario is scattered to every worker once; poses go out in batches of up to
    ``_MAX_BATCH``. LocalCluster workers are spawned processes: a script that runs this
    at import level needs the usual ``if __name__ == "__main__":`` guard.
    """

    def __init__(self, workers: int = 1, scheduler: str | None = None, client: Any = None):
        self.workers = int(workers)
        self.scheduler = scheduler
        self.client = client

    def map_poses(self, runner: PoseRunner[_Res], tasks: Sequence[Task]) -> Iterator[_Res]:
        if not tasks:
            return
        if self.client is not None:
            yield from _ordered(self.client, runner, tasks)
            return
        with dask_client(workers=self.workers, scheduler=self.scheduler) as client:
            yield from _ordered(client, runner, tasks)


def _ordered(client: Any, runner: PoseRunner[_Res], tasks: Sequence[Task]) -> Iterator[_Res]:
    """Submit batches of poses with a bounded window, yield the poses in task order."""
    threads = max(1, sum(client.nthreads().values()))
    batch = max(1, min(_MAX_BATCH, len(tasks) // (threads * 16)))
    batches = [list(tasks[i : i + batch]) for i in range(0, len(tasks), batch)]
    token = scenario_token(runner.scenario)
    [scen] = client.scatter([runner.scenario], broadcast=True, hash=False)
    calls = [(token, type(runner), scen, b) for b in batches]
    for results in _window(client, _run_batch, calls):
        yield from results


def _window(client: Any, fn: Callable[..., Any], calls: Sequence[tuple[Any, ...]]) -> Iterator[Any]:
    """``fn(*args)`` for each of ``calls`` on the cluster, in order, a bounded number in
    flight (``_IN_FLIGHT_PER_THREAD`` per worker thread)."""
    threads = max(1, sum(client.nthreads().values()))
    window = threads * _IN_FLIGHT_PER_THREAD
    pending: deque[Any] = deque()
    nxt = 0
    while nxt < len(calls) or pending:
        while nxt < len(calls) and len(pending) < window:
            pending.append(client.submit(fn, *calls[nxt], pure=False))
            nxt += 1
        fut = pending.popleft()
        result = fut.result()
        fut.release()
        yield result


def dask_map(
    fn: Callable[[T], R],
    items: Sequence[T],
    *,
    workers: int = 1,
    scheduler: str | None = None,
    client: Any = None,
) -> Iterator[R]:
    """``fn(item)`` for every item on a dask cluster, yielded in the order of ``items``.

    For independent jobs such as the grid points of a study. ``fn`` must be importable
    by the workers (a module-level function). With ``client`` the running cluster is
    used; otherwise as :func:`dask_client` (``workers`` / ``scheduler``).
    """
    if not items:
        return
    calls = [(item,) for item in items]
    if client is not None:
        yield from _window(client, fn, calls)
        return
    with dask_client(workers=workers, scheduler=scheduler) as c:
        yield from _window(c, fn, calls)


# ---- by name ---------------------------------------------------------------------------
#: Executor names accepted by :func:`make_executor` (and ``simulate_dataset(executor=)``).
EXECUTORS: dict[str, type[Executor]] = {"process": ProcessPoolBackend, "dask": DaskBackend}


def make_executor(name: str, *, workers: int, scheduler: str | None = None) -> Executor:
    """The executor called ``name`` (a key of :data:`EXECUTORS`) with ``workers`` processes.

    ``scheduler`` is the address of a running dask scheduler (``"dask"`` only; ignored by
    the process pool, as by ``simulate_dataset``).
    """
    if name == "process":
        return ProcessPoolBackend(workers)
    if name == "dask":
        return DaskBackend(workers, scheduler=scheduler)
    raise SimulationInputError(
        f"executor must be one of {', '.join(map(repr, EXECUTORS))}, got {name!r}"
    )
