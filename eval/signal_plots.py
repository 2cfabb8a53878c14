"""A-scan and B-scan pictures of a dataset (``gwogm plot ascan|bscan``).

They show the signal chain of ogm (band-pass, matched filter, Hilbert envelope,
normalisation to the reference echo, threshold) on the stored A-scans, with the true
arrivals of simulated data marked, so a user can see why an echo was or was not found.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import EvalInputError

if TYPE_CHECKING:
    import ogm

__all__ = ["plot_ascan", "plot_bscan"]


#: Line colour of a true arrival by its kind (``truth/arrivals/kind``, docs/dataset.md).
_KIND_COLOURS = {
    "direct": "0.4",
    "reflection": "tab:red",
    "diffraction": "tab:purple",
    "conversion": "tab:green",
}


def _processed(
    ds: ogm.Dataset, params: ogm.MappingParams, block: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float]:
    from scipy.signal import butter, sosfiltfilt

    from ogm.echoes import _reference_level, envelopes

    sos = butter(
        params.filter_order,
        [params.band_low, params.band_high],
        "bandpass",
        fs=ds.sample_rate,
        output="sos",
    )
    filtered = sosfiltfilt(sos, np.asarray(block, dtype=np.float64), axis=-1)
    env, _noise = envelopes(block, ds.excitation, ds.sample_rate, params)
    ref = _reference_level(ds, params)
    if ref is None:  # no reference: normalise to the largest envelope shown
        ref = float(env.max()) or 1.0
    return filtered, env / ref, ref


def plot_ascan(
    dataset: str | Path, output: str | Path, *, pose: int = 0, arrangement: int = 0
) -> None:
    """Raw, band-passed and normalised-envelope traces of every receiver at one pose and
    arrangement, with the detection threshold and (simulated data) the true arrivals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import ogm

    ds = ogm.read_dataset(dataset)
    P, A, R, _T = ds.ascan.shape
    if not 0 <= pose < P:
        raise EvalInputError(f"--pose {pose} is out of range 0..{P - 1}")
    if not 0 <= arrangement < A:
        raise EvalInputError(f"--arrangement {arrangement} is out of range 0..{A - 1}")
    params = ogm.MappingParams.from_dataset(ds)
    block = np.asarray(ds.ascan[pose, arrangement], dtype=np.float64)
    filtered, env, _ = _processed(ds, params, block)
    t_us = ds.time * 1e6
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True, constrained_layout=True)
    for r in range(R):
        axes[0].plot(t_us, block[r], lw=0.6, label=f"R{r + 1}")
        axes[1].plot(t_us, filtered[r], lw=0.6, label=f"R{r + 1}")
        axes[2].plot(t_us, 20 * np.log10(env[r] + 1e-9), lw=0.8, label=f"R{r + 1}")
    thr = params.threshold_db
    axes[2].axhline(thr, color="k", ls="--", lw=0.8, label=f"threshold {thr:g} dB")
    if ds.attrs.get("dead_zone", 0.0) > 0:
        for ax in axes:
            ax.axvspan(0, ds.attrs["dead_zone"] * 1e6, color="0.85", zorder=0)
    if ds.truth is not None:
        a = ds.truth.arrivals
        sel = (a["pose"] == pose) & (a["arrangement"] == arrangement)
        amp = a["amplitude"][sel]
        strong = amp >= 10 ** (thr / 20) / 3
        for t, kind, rec in zip(
            a["time"][sel][strong], a["kind"][sel][strong], a["receiver"][sel][strong], strict=True
        ):
            axes[2].axvline(
                t * 1e6,
                color=_KIND_COLOURS.get(str(kind), "k"),
                lw=0.6,
                ls="-" if rec == 0 else ":",
                alpha=0.7,
            )
        axes[2].plot([], [], color="tab:red", lw=0.6, label="true reflection (R1 -, R2 :)")
    axes[0].set_ylabel("raw (reference units)")
    axes[1].set_ylabel(f"band-pass {params.band_low / 1e3:g}-{params.band_high / 1e3:g} kHz")
    axes[2].set_ylabel("envelope, dB re reference")
    axes[2].set_ylim(thr - 30, 10)
    axes[2].set_xlabel("time, us")
    heading = np.rad2deg(ds.pose[pose, 2] + ds.arrangement[arrangement])
    axes[0].set_title(
        f"pose {pose} at ({ds.pose[pose, 0]:.3f}, {ds.pose[pose, 1]:.3f}) m, beam {heading:.0f} deg"
    )
    for ax in axes:
        ax.legend(loc="upper right", fontsize=7)
    fig.savefig(output, dpi=110)
    plt.close(fig)


def plot_bscan(
    dataset: str | Path, output: str | Path, *, arrangement: int = 0, receiver: int = 0
) -> None:
    """Normalised envelopes (dB) of every pose as an image: pose against time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
    fig, ax = plt.subplots(figsize=(10, 6), constrained_layout=True)
    im = ax.pcolormesh(
        ds.time * 1e6,
        np.arange(P),
        rows,
        vmin=params.threshold_db - 20,
        vmax=10,
        cmap="magma",
        shading="nearest",
    )
    fig.colorbar(im, ax=ax, label="envelope, dB re reference")
    ax.set_xlabel("time, us")
    ax.set_ylabel("pose")
    ax.set_title(
        f"B-scan, arrangement {np.rad2deg(ds.arrangement[arrangement]):.0f} deg, "
        f"receiver R{receiver + 1}"
    )
    fig.savefig(output, dpi=110)
    plt.close(fig)
