"""Figures of the full-wave validation; the only module of :mod:`fullwave` that imports
matplotlib (inside the functions, with the non-interactive Agg backend)."""

from __future__ import annotations

from pathlib import Path

from .compare import CaseResult

__all__ = ["plot_case"]


def plot_case(res: CaseResult, path: Path) -> None:
    """Overlay of the ray and full-wave A-scans of every receiver (matplotlib, Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = res.ray.shape[0]
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.4 * n + 0.6), sharex=True, squeeze=False)
    tus = res.time * 1e6
    for r in range(n):
        ax = axes[r, 0]
        ax.plot(tus, res.fw[r], lw=1.0, color="k", label="full wave (devito)")
        ax.plot(tus, res.ray[r], lw=1.0, color="tab:orange", alpha=0.85, label="ray model")
        for e in res.record["echoes"]:
            if e["receiver"] == r:
                ax.axvline(e["t_ray_us"], color="tab:blue", lw=0.6, ls="--")
        ax.set_ylabel(f"R{r + 1} (ref. units)")
        c = res.record["correlation_per_receiver"][r]
        ax.set_title(f"R{r + 1}: correlation {c:.3f}", fontsize=9, loc="right")
    axes[0, 0].legend(loc="upper left", fontsize=8)
    axes[-1, 0].set_xlabel("time (us)")
    fig.suptitle(res.case.title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
