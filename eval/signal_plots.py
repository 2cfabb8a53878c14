"""The signals behind the A-scan and B-scan figures of a dataset (``gwogm plot
ascan|bscan``; :func:`eval.plots.plot_ascan` and :func:`eval.plots.plot_bscan` draw them).

They follow the signal chain of ogm (band-pass, matched filter, Hilbert envelope,
normalisation to the reference echo, threshold) on the stored A-scans, so a user can see
why an echo was or was not found.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import EvalInputError

if TYPE_CHECKING:
    import ogm

__all__ = ["AscanTraces", "BscanRows", "ascan_traces", "bscan_rows"]


@dataclass(frozen=True)
class AscanTraces:
    """Every receiver's traces at one pose and arrangement, each (receiver, time).

    Attributes
    ----------
    ds, params : the dataset and its mapping parameters
    pose, arrangement : int
    raw : reference units, as stored
    filtered : raw after ogm's band-pass
    envelope : envelope normalised to the reference echo (1 = the reference level)
    """

    ds: ogm.Dataset
    params: ogm.MappingParams
    pose: int
    arrangement: int
    raw: np.ndarray
    filtered: np.ndarray
    envelope: np.ndarray


@dataclass(frozen=True)
class BscanRows:
    """One receiver's normalised envelope at every pose, dB re the reference, (pose, time)."""

    ds: ogm.Dataset
    params: ogm.MappingParams
    arrangement: int
    receiver: int
    envelope_db: np.ndarray


def _processed(
    ds: ogm.Dataset, params: ogm.MappingParams, block: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float]:
    from scipy.signal import butter, sosfiltfilt

    from ogm.echoes import envelopes, reference_level

    sos = butter(
        params.filter_order,
        [params.band_low, params.band_high],
        "bandpass",
        fs=ds.sample_rate,
        output="sos",
    )
    filtered = sosfiltfilt(sos, np.asarray(block, dtype=np.float64), axis=-1)
    env, _noise = envelopes(block, ds.excitation, ds.sample_rate, params)
    ref = reference_level(ds, params)
    if ref is None:  # no reference: normalise to the largest envelope shown
        ref = float(env.max()) or 1.0
    return filtered, env / ref, ref


def ascan_traces(dataset: str | Path, *, pose: int = 0, arrangement: int = 0) -> AscanTraces:
    """Raw, band-passed and normalised-envelope traces of every receiver at one pose and
    arrangement of the dataset file ``dataset``."""
    import ogm

    ds = ogm.read_dataset(dataset)
    P, A, _R, _T = ds.ascan.shape
    if not 0 <= pose < P:
        raise EvalInputError(f"--pose {pose} is out of range 0..{P - 1}")
    if not 0 <= arrangement < A:
        raise EvalInputError(f"--arrangement {arrangement} is out of range 0..{A - 1}")
    params = ogm.MappingParams.from_dataset(ds)
    block = np.asarray(ds.ascan[pose, arrangement], dtype=np.float64)
    filtered, env, _ = _processed(ds, params, block)
    return AscanTraces(ds, params, pose, arrangement, block, filtered, env)


def bscan_rows(dataset: str | Path, *, arrangement: int = 0, receiver: int = 0) -> BscanRows:
    """Normalised envelopes (dB) of one receiver and arrangement at every pose."""
    import ogm

    ds = ogm.read_dataset(dataset)
    P, A, R, _T = ds.ascan.shape
    if not 0 <= arrangement < A:
        raise EvalInputError(f"--arrangement {arrangement} is out of range 0..{A - 1}")
    if not 0 <= receiver < R:
        raise EvalInputError(f"--receiver {receiver} is out of range 0..{R - 1}")
    params = ogm.MappingParams.from_dataset(ds)
    rows = np.empty((P, ds.time.size))
    for i, block in ds.ascan.iter_poses():
        _f, env, _ = _processed(ds, params, block[arrangement, receiver][None, :])
        rows[i] = 20 * np.log10(env[0] + 1e-9)
    return BscanRows(ds, params, arrangement, receiver, rows)
