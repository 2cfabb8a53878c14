"""The memory a simulation needs, estimated from the scenario before it starts.

:func:`simulate_memory` counts what :func:`gwsim.simulate_dataset` holds at once, in
bytes; the command line compares it with the bound of :mod:`gwcore.resources` before it
opens the output (``gwogm simulate --max-memory``).

What is counted, per process (each pool worker and the main process, which builds a
simulator of its own):

- the pose's A-scans, (A, R, T) float32, three times: the array, its byte-shuffled copy
  and its compressed chunk (:func:`gwsim.dataset.encode_chunk`; noise barely compresses);
- the frequency-domain work of one A-scan: the synthesizer's FFT length ``nfft``
  (:func:`gwsim.synthesis.record_lengths`), as float64 and complex128 spectra and their
  temporaries, ``WORK_ARRAYS`` x ``nfft`` x 8 bytes;
- the time-domain work (clean signal, noise, coherent noise, filtering),
  ``TIME_ARRAYS`` x T x 8 bytes;

plus, with a pool, the results in flight in the main process: ``2 workers + 2`` encoded
poses of (A, R, T) float32 (the window of :mod:`gwsim.simulate`).

Consistency with the scenario validator: ``scenarios`` accepts up to
``MAX_SAMPLES`` = 1e8 samples per A-scan (sample_rate x duration), a cap on one record,
not on a run. At that limit ``nfft`` is 2**27 and one process needs more than
:data:`gwcore.resources.DEFAULT_BOUND` for its FFT work alone (2**27 x 8 x 8 B = 8 GiB),
so every scenario the validator lets through at its limit is refused up front instead of
failing with a MemoryError after minutes (``tests/cli`` checks this).
"""

from __future__ import annotations

from scenarios import Scenario

from .synthesis import record_lengths

__all__ = [
    "WORK_ARRAYS",
    "TIME_ARRAYS",
    "simulate_memory",
]

#: float64-sized arrays of length nfft alive while one A-scan is synthesised (the
#: complex spectrum counts two).
WORK_ARRAYS = 8
#: float64 arrays of length T alive while one A-scan is synthesised and digitised.
TIME_ARRAYS = 6


def simulate_memory(scenario: Scenario, *, workers: int = 1) -> int:
    """Bytes :func:`gwsim.simulate_dataset` holds at once for ``scenario`` with
    ``workers`` processes (see the module docstring for what is counted)."""
    n_time, _, nfft = record_lengths(scenario)
    A = len(scenario.robot.arrangements_deg)
    R = len(scenario.transducer.receivers)
    pose = A * R * n_time * 4
    per_process = 3 * pose + WORK_ARRAYS * nfft * 8 + TIME_ARRAYS * n_time * 8
    if workers <= 1:
        return per_process
    in_flight = (2 * workers + 2) * pose
    return (workers + 1) * per_process + in_flight
