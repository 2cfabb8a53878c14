"""The memory a simulation needs, estimated from the scenario before it starts.

:func:`simulate_memory` counts what :func:`gwsim.simulate_dataset` holds at once, in
bytes; :func:`check_memory` refuses a run above a bound with one line
(:class:`~gwcore.errors.ResourceError`). The command line calls both before it opens
the output (``gwogm simulate --max-memory``).

What is counted, per process (each pool worker and the main process, which builds a
simulator of its own):

- the pose's A-scans, (A, R, T) float32, three times: the array, its byte-shuffled copy
  and its compressed chunk (:func:`gwsim.dataset.encode_chunk`; noise barely compresses);
- the frequency-domain work of one A-scan: an FFT length ``nfft``, the power of two above
  the record plus the burst's tail (:class:`gwsim.synthesis.Synthesizer`), as float64
  and complex128 spectra and their temporaries, ``WORK_ARRAYS`` x ``nfft`` x 8 bytes;
- the time-domain work (clean signal, noise, coherent noise, filtering),
  ``TIME_ARRAYS`` x T x 8 bytes;

plus, with a pool, the results in flight in the main process: ``2 workers + 2`` encoded
poses of (A, R, T) float32 (the window of :mod:`gwsim.simulate`).

Consistency with the scenario validator: ``scenarios`` accepts up to
``MAX_SAMPLES`` = 1e8 samples per A-scan (sample_rate x duration), a cap on one record,
not on a run. At that limit ``nfft`` is 2**27 and one process needs more than
:data:`DEFAULT_BOUND` for its FFT work alone (2**27 x 8 x 8 B = 8 GiB), so every scenario
the validator lets through at its limit is refused here up front instead of failing with
a MemoryError after minutes (``tests/cli`` checks this).
"""

from __future__ import annotations

import math
import os

from gwcore.errors import ResourceError
from scenarios import Scenario

__all__ = [
    "DEFAULT_BOUND",
    "WORK_ARRAYS",
    "TIME_ARRAYS",
    "default_bound",
    "simulate_memory",
    "check_memory",
    "format_bytes",
]

#: Largest estimate accepted without ``--max-memory``, bytes (also at most half the
#: physical memory, :func:`default_bound`).
DEFAULT_BOUND = 8 * 2**30
#: float64-sized arrays of length nfft alive while one A-scan is synthesised (the
#: complex spectrum counts two).
WORK_ARRAYS = 8
#: float64 arrays of length T alive while one A-scan is synthesised and digitised.
TIME_ARRAYS = 6


def default_bound() -> int:
    """:data:`DEFAULT_BOUND`, or half the physical memory when that is less."""
    try:
        physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return DEFAULT_BOUND
    return min(DEFAULT_BOUND, physical // 2) if physical > 0 else DEFAULT_BOUND


def _nfft(scenario: Scenario) -> int:
    acq, exc = scenario.acquisition, scenario.excitation
    tail = (exc.cycles + 4 * scenario.transducer.periods + 8) / exc.frequency
    n = acq.duration * acq.sample_rate + tail * acq.sample_rate
    return int(2 ** math.ceil(math.log2(max(n, 2.0))))


def simulate_memory(scenario: Scenario, *, workers: int = 1) -> int:
    """Bytes :func:`gwsim.simulate_dataset` holds at once for ``scenario`` with
    ``workers`` processes (see the module docstring for what is counted)."""
    acq = scenario.acquisition
    n_time = int(round(acq.duration * acq.sample_rate))
    A = len(scenario.robot.arrangements_deg)
    R = len(scenario.transducer.receivers)
    pose = A * R * n_time * 4
    per_process = 3 * pose + WORK_ARRAYS * _nfft(scenario) * 8 + TIME_ARRAYS * n_time * 8
    if workers <= 1:
        return per_process
    in_flight = (2 * workers + 2) * pose
    return (workers + 1) * per_process + in_flight


def format_bytes(n: float) -> str:
    """``8.0 GiB``, ``512 MiB``, ``3.2 kiB``."""
    for unit, size in (("GiB", 2**30), ("MiB", 2**20), ("kiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} B"


def check_memory(need: int, bound: int | None, what: str) -> None:
    """Refuse ``need`` bytes above ``bound`` (None: :func:`default_bound`)."""
    limit = default_bound() if bound is None else bound
    if need > limit:
        raise ResourceError(
            f"{what} needs about {format_bytes(need)} of memory, more than the bound of "
            f"{format_bytes(limit)}; reduce the work or raise max_memory"
        )
