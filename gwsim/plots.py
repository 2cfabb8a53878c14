"""Figures of the simulator; the only module of :mod:`gwsim` that imports matplotlib
(inside the functions, with the non-interactive Agg backend).

- :func:`plot_sweep`: the frequency sweep of :func:`gwsim.sweep.frequency_sweep`, the
  picture of the paper's Fig. 12b.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .sweep import SweepResult

__all__ = ["plot_sweep"]


def plot_sweep(result: SweepResult, path: str | Path, *, dynamic_range_db: float = 40.0) -> None:
    """Envelopes (dB) against time and excitation frequency, with the expected first-order
    arrival times of each mode from the weld(s) and the far edge drawn over them (at the
    group velocity of the frequency where that mode's received spectrum peaks)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.signal import hilbert

    env = np.abs(hilbert(result.signal, axis=1))
    db = 20 * np.log10(env / env.max() + 1e-12)
    fig, ax = plt.subplots(figsize=(8, 5), constrained_layout=True)
    t_us = result.time * 1e6
    f_k = result.frequencies / 1e3
    im = ax.pcolormesh(
        t_us, f_k, db, vmin=-dynamic_range_db, vmax=0, cmap="magma", shading="nearest"
    )
    fig.colorbar(im, ax=ax, label="envelope, dB re max")
    styles = {"SH0": "--", "SH1": ":", "SH2": "-."}
    first = [p for p in result.paths if p[0] == "reflection" and len(p[1]) == 1]
    for mode in result.modes:
        for kind in ("weld", "outer", "cut"):
            ls = [p[2] for p in first if result.reflector_kind[p[1][0]] == kind]
            if not ls:
                continue
            L = min(ls) if kind == "weld" else max(ls)
            t = L / result.group_velocity[mode] * 1e6
            ax.plot(
                t,
                f_k,
                styles.get(mode, "-"),
                color="cyan" if kind == "weld" else "white",
                lw=1.2,
                label=f"{mode} {'weld' if kind == 'weld' else 'far edge'}",
            )
    ax.set_xlabel("time, us")
    ax.set_ylabel("excitation frequency, kHz")
    ax.set_title("Frequency sweep (cf. paper Fig. 12b)")
    ax.legend(loc="upper right", fontsize=8, framealpha=0.5)
    fig.savefig(path, dpi=120)
    plt.close(fig)
