"""Every figure of :mod:`eval`, the only module of it that imports matplotlib.

- a scored map: the map with the true geometry, the range-error histogram (7 bins as
  the paper's Fig. 14b, and 1 mm bins) and a per-arrangement comparison
  (:func:`write_plots`);
- a dataset's signals: A-scans of one pose, a B-scan of every pose
  (:func:`plot_ascan`, :func:`plot_bscan`; the traces from :mod:`eval.signal_plots`);
- a study: scores against each varied key (:func:`plot_study`).

matplotlib is imported inside the functions with the non-interactive Agg backend, so
importing :mod:`eval` never needs a display.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from gwcore.atomic import atomic_path
from ogm.plots import fit_to_pixels

from .defaults import PAPER_SIGMA_MM
from .errors import EvalInputError
from .truth import TrueGeometry

if TYPE_CHECKING:
    from .scores import Scored

__all__ = [
    "image_formats",
    "KIND_STYLE",
    "plot_arrangements",
    "plot_ascan",
    "plot_bscan",
    "plot_histogram",
    "plot_map",
    "plot_study",
    "write_plots",
]

#: Line colour and style of each true feature kind in map overlays.
KIND_STYLE: dict[str, dict[str, Any]] = {
    "outer": {"color": "tab:red", "linestyle": "-"},
    "cut": {"color": "tab:orange", "linestyle": "-"},
    "hole": {"color": "tab:purple", "linestyle": "-"},
    "weld": {"color": "tab:blue", "linestyle": "--"},
}
#: Line colour of a true arrival by its kind (``truth/arrivals/kind``, docs/dataset.md).
ARRIVAL_COLOURS = {
    "direct": "0.4",
    "reflection": "tab:red",
    "diffraction": "tab:purple",
    "conversion": "tab:green",
}


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - matplotlib is a dependency
        raise EvalInputError("plots need matplotlib: pip install matplotlib") from e
    return plt


def image_formats() -> set[str]:
    """File extensions (without the dot) that the figures of every stage can be saved as:
    matplotlib's, which every ``plots.py`` saves through."""
    from matplotlib.backend_bases import FigureCanvasBase

    return set(FigureCanvasBase.get_supported_filetypes())


#: dots per inch of the figures :func:`_save` writes.
DPI = 120


def _save(fig: Any, path: str | os.PathLike[str]) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(p, suffix=p.suffix or ".png") as tmp:
        fig.savefig(tmp, dpi=DPI, bbox_inches="tight")
    return p


def draw_truth(ax: Any, truth: TrueGeometry, *, linewidth: float = 0.9) -> None:
    """Draw the true segments on ``ax`` (world metres), one legend entry per kind."""
    for kind in truth.kinds_present():
        seg = truth.segments[truth.kind == kind]
        xs = np.column_stack([seg[:, 0], seg[:, 2], np.full(len(seg), np.nan)]).ravel()
        ys = np.column_stack([seg[:, 1], seg[:, 3], np.full(len(seg), np.nan)]).ravel()
        ax.plot(xs, ys, linewidth=linewidth, label=f"true {kind}", **KIND_STYLE[kind])


def _occupancy_figure(log_odds: Any, grid: Any, width: float) -> tuple[Any, Any]:
    """A figure ``width`` inches wide (at :data:`DPI`) with the occupancy probability of
    ``log_odds`` on ``grid`` (origin, resolution m) drawn in grey, black occupied, white
    free (:func:`ogm.plots.fit_to_pixels`: a grid much larger than the picture in its
    darkest blocks); the axes span the grid. Returns (figure, axes)."""
    plt = _pyplot()
    lo = np.asarray(log_odds, dtype=float)
    p = 1.0 - 1.0 / (1.0 + np.exp(np.clip(lo, -50, 50)))
    ny, nx = lo.shape
    r = float(grid.resolution)
    ox, oy = (float(v) for v in np.asarray(grid.origin).reshape(2))
    img, shown = fit_to_pixels(1.0 - p, (ox, oy), r, int(width * DPI))
    aspect = (ny / nx) if nx else 1.0
    fig, ax = plt.subplots(figsize=(width, max(3.0, width * aspect)))
    ax.imshow(img, origin="lower", extent=shown, cmap="gray", vmin=0, vmax=1,
              interpolation="nearest")  # fmt: skip
    ax.set_xlim(ox, ox + nx * r)
    ax.set_ylim(oy, oy + ny * r)
    return fig, ax


def plot_map(
    truth: TrueGeometry,
    log_odds: Any,
    grid: Any,
    path: str | os.PathLike[str],
    *,
    poses: Any = None,
    walls: Any = None,
    title: str = "",
) -> Path:
    """Occupancy probability (white free, grey unknown, black occupied) with the true
    geometry drawn over it and, optionally, the robot's poses (x, y in m) and the map's
    wall segments ((n, 4) ``x0, y0, x1, y1``, m)."""
    plt = _pyplot()
    fig, ax = _occupancy_figure(log_odds, grid, 9.0)
    draw_truth(ax, truth)
    if poses is not None:
        pp = np.asarray(poses, dtype=float).reshape(-1, 3)
        ax.plot(pp[:, 0], pp[:, 1], ".", color="tab:green", markersize=3, label="poses")
    if walls is not None and len(walls):
        seg = np.asarray(walls, dtype=float).reshape(-1, 4)
        for i, (x0, y0, x1, y1) in enumerate(seg):
            ax.plot(
                [x0, x1], [y0, y1], "-", color="tab:orange", linewidth=1.2,
                label="walls (fitted)" if i == 0 else None,
            )  # fmt: skip
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.set_title(title or "occupancy map (black occupied, white free) and true geometry")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    out = _save(fig, path)
    plt.close(fig)
    return out


def plot_histogram(
    errors_mm: Any,
    path: str | os.PathLike[str],
    *,
    bins: int = 7,
    fine_width_mm: float = 1.0,
    title: str = "",
) -> Path:
    """Range-error histogram: 7 bins over the errors' range (as Fig. 14b) and 1 mm bins,
    with +-1 sigma of the errors and the paper's +-1.7 mm marked."""
    from .range_error import error_histogram, fine_histogram, range_statistics

    plt = _pyplot()
    e = np.asarray(errors_mm, dtype=float)
    e = e[np.isfinite(e)]
    st = range_statistics(e)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, (edges, counts), label in (
        (axes[0], error_histogram(e, bins=bins), f"{bins} bins (as the paper's Fig. 14b)"),
        (axes[1], fine_histogram(e, width=fine_width_mm), f"{fine_width_mm:g} mm bins"),
    ):
        if len(counts):
            ax.bar(
                edges[:-1],
                counts,
                width=np.diff(edges),
                align="edge",
                color="0.6",
                edgecolor="k",
                linewidth=0.5,
            )
        mu, sd = st["bias"], st["sigma"]
        if np.isfinite(sd):
            for s in (-1, 1):
                ax.axvline(
                    mu + s * sd,
                    color="tab:blue",
                    linestyle="-",
                    linewidth=1.2,
                    label=f"bias +- 1 sigma = {sd:.2f} mm" if s > 0 else None,
                )
        for s in (-1, 1):
            ax.axvline(
                s * PAPER_SIGMA_MM,
                color="tab:red",
                linestyle="--",
                linewidth=1.0,
                label=f"paper +- {PAPER_SIGMA_MM} mm" if s > 0 else None,
            )
        ax.set_xlabel("range error, measured - true (mm)")
        ax.set_ylabel("echoes")
        ax.set_title(label, fontsize=10)
        ax.legend(fontsize=8)
    fig.suptitle(
        title
        or f"range error: n = {st['n']}, bias = {st['bias']:.2f} mm, "
        f"sigma = {st['sigma']:.2f} mm, RMSE = {st['rmse']:.2f} mm"
    )
    out = _save(fig, path)
    plt.close(fig)
    return out


def plot_arrangements(breakdown: dict[str, Any], path: str | os.PathLike[str]) -> Path:
    """Per-arrangement bars: matched echoes, sigma (paper's 1.7 mm marked), outlier and
    miss rates. ``breakdown`` is ``scores["range_breakdown"]["arrangement"]``."""
    plt = _pyplot()
    names = list(breakdown)
    x = np.arange(len(names))

    def col(key: str) -> Any:
        return np.array(
            [np.nan if breakdown[n][key] is None else breakdown[n][key] for n in names],
            dtype=float,
        )

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    axes[0].bar(x, col("n"), color="0.6", edgecolor="k")
    axes[0].set_ylabel("matched echoes")
    axes[1].bar(x, col("sigma_mm"), color="tab:blue")
    axes[1].axhline(PAPER_SIGMA_MM, color="tab:red", linestyle="--", label="paper 1.7 mm")
    axes[1].set_ylabel("range sigma (mm)")
    axes[1].legend(fontsize=8)
    axes[2].bar(x - 0.2, col("outlier_rate"), width=0.4, label="outlier rate")
    axes[2].bar(x + 0.2, col("miss_rate"), width=0.4, label="miss rate")
    axes[2].set_ylim(0, 1)
    axes[2].set_ylabel("fraction")
    axes[2].legend(fontsize=8)
    for ax in axes:
        ax.set_xticks(x, [f"{n} deg" for n in names])
        ax.set_xlabel("arrangement")
    fig.suptitle(
        "per arrangement (a 45 deg beam sees no wall of a rectangle at normal incidence)"
        if "45" in names
        else "per arrangement"
    )
    out = _save(fig, path)
    plt.close(fig)
    return out


def write_plots(
    scored: Scored, outdir: str | os.PathLike[str], *, poses: Any = None
) -> dict[str, Path]:
    """Write ``map_truth.png``, ``range_histogram.png`` and ``arrangements.png`` into
    ``outdir``; returns name (``map_truth``, ``histogram``, ``arrangements``) -> path."""
    d = Path(outdir)
    s = scored.scores
    m = s["map"]
    f1 = "n/a" if m["f1"] is None else f"{m['f1']:.3f}"
    cov = "n/a" if m["coverage"] is None else f"{m['coverage']:.3f}"
    return {
        "map_truth": plot_map(
            scored.truth,
            scored.omap.log_odds,
            scored.omap.grid,
            d / "map_truth.png",
            poses=poses,
            walls=getattr(getattr(scored.omap, "walls", None), "segments", None),
            title=f"map and true geometry: F1 {f1}, coverage {cov}",
        ),
        "histogram": plot_histogram(scored.range.match.error * 1e3, d / "range_histogram.png"),
        "arrangements": plot_arrangements(
            s["range_breakdown"]["arrangement"], d / "arrangements.png"
        ),
    }


# ---- a dataset's signals ---------------------------------------------------------------
def plot_ascan(
    dataset: str | Path, output: str | Path, *, pose: int = 0, arrangement: int = 0
) -> None:
    """Raw, band-passed and normalised-envelope traces of every receiver at one pose and
    arrangement, with the detection threshold and (simulated data) the true arrivals."""
    from .signal_plots import ascan_traces

    plt = _pyplot()
    tr = ascan_traces(dataset, pose=pose, arrangement=arrangement)
    ds, params, block, filtered, env = tr.ds, tr.params, tr.raw, tr.filtered, tr.envelope
    t_us = ds.time * 1e6
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True, constrained_layout=True)
    for r in range(block.shape[0]):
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
                color=ARRIVAL_COLOURS.get(str(kind), "k"),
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
    from .signal_plots import bscan_rows

    plt = _pyplot()
    b = bscan_rows(dataset, arrangement=arrangement, receiver=receiver)
    ds, params = b.ds, b.params
    fig, ax = plt.subplots(figsize=(10, 6), constrained_layout=True)
    im = ax.pcolormesh(
        ds.time * 1e6,
        np.arange(b.envelope_db.shape[0]),
        b.envelope_db,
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


# ---- a study ---------------------------------------------------------------------------
class StudyRows(Protocol):
    """What :func:`plot_study` reads of an :class:`eval.study.StudyResult`."""

    @property
    def axes(self) -> dict[str, list[Any]]: ...

    @property
    def rows(self) -> list[dict[str, Any]]: ...

    def labels(self, key: str) -> list[str]: ...


def plot_study(result: StudyRows, outdir: str | os.PathLike[str]) -> dict[str, Path]:
    """``study_<key>.png`` per varied key: F1, coverage and sigma against its values."""
    plt = _pyplot()
    files: dict[str, Path] = {}
    panels = (("map.f1", "F1"), ("map.coverage", "coverage"), ("range.sigma_mm", "sigma (mm)"))
    for key, values in result.axes.items():
        labels = result.labels(key)
        numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
        xs = [float(v) for v in values] if numeric else list(range(len(values)))
        fig, axs = plt.subplots(1, 3, figsize=(13, 3.8))
        for ax, (metric, name) in zip(axs, panels, strict=True):
            means = []
            for x, lab in zip(xs, labels, strict=True):
                ys = [r[metric] for r in result.rows if r[key] == lab and r[metric] is not None]
                ax.plot([x] * len(ys), ys, "o", color="tab:blue", alpha=0.5, markersize=4)
                means.append(float(np.mean(ys)) if ys else np.nan)
            ax.plot(xs, means, "-", color="k", label="mean over other keys")
            if metric == "range.sigma_mm":
                ax.axhline(PAPER_SIGMA_MM, color="tab:red", linestyle="--", label="paper 1.7 mm")
            ax.set_xticks(xs, labels, rotation=30 if not numeric else 0)
            ax.set_xlabel(key)
            ax.set_ylabel(name)
            ax.legend(fontsize=7)
        fig.suptitle(f"study: scores against {key}")
        safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", key)
        files[f"plot:{key}"] = _save(fig, Path(outdir) / f"study_{safe}.png")
        plt.close(fig)
    return files


def suite_boxplots(results: list[tuple[str, list[dict[str, float]]]], path: str) -> None:
    """The suite leaderboard's figure (``eval.suite``): box plots of the per-plate F1 and
    range sigma (mm) of each mapper, ``results`` = ``[(mapper, per-plate rows)]``."""
    import math

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 4))
    names = [name for name, _ in results]
    for ax, key, label in ((axes[0], "f1", "F1"), (axes[1], "range_sigma_mm", "range sigma, mm")):
        data = [[x for x in (row[key] for row in rows) if not math.isnan(x)] for _, rows in results]
        ax.boxplot([d if d else [math.nan] for d in data])
        ax.set_xticks(range(1, len(names) + 1), names)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(-0.02, 1.02)
    fig.suptitle("per-plate scores")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def slam_trajectory_figure(
    omap: Any, true: Any, believed: Any, corrected: Any, ds: Any, path: str | os.PathLike[str]
) -> Path:
    """The SLAM map (occupancy, its walls) with the true geometry and three trajectories:
    true (``truth/pose``), believed (odometry) and corrected (SLAM), m
    (docs/slam.md, "Figures")."""
    from .truth import truth_from_dataset

    plt = _pyplot()
    fig, ax = _occupancy_figure(omap.log_odds, omap.grid, 10.0)
    draw_truth(ax, truth_from_dataset(ds), linewidth=0.7)
    for q, style, label in (
        (true, dict(color="black", linewidth=1.6), "true"),
        (believed, dict(color="tab:red", linewidth=1.0, linestyle="--"), "believed (odometry)"),
        (corrected, dict(color="tab:blue", linewidth=1.0), "corrected (SLAM)"),
    ):
        qq = np.asarray(q, dtype=float)
        ax.plot(qq[:, 0], qq[:, 1], label=label, **style)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.set_title("SLAM map with the true, believed and corrected trajectories")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    out = _save(fig, path)
    plt.close(fig)
    return out


def slam_error_figure(
    travelled: Any, true: Any, believed: Any, corrected: Any, sigma: Any,
    path: str | os.PathLike[str],
) -> Path:  # fmt: skip
    """Position error (mm) and heading error (deg) against the distance travelled (m),
    odometry and SLAM, with the SLAM estimate's own 1-sigma (the larger of its x and y
    marginal stds) as a band."""
    plt = _pyplot()
    s = np.asarray(travelled, dtype=float)
    t = np.asarray(true, dtype=float)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for q, color, label in ((believed, "tab:red", "odometry"), (corrected, "tab:blue", "SLAM")):
        qq = np.asarray(q, dtype=float)
        a1.plot(s, 1e3 * np.hypot(*(qq[:, :2] - t[:, :2]).T), color=color, label=label)
        dh = np.remainder(qq[:, 2] - t[:, 2] + np.pi, 2 * np.pi) - np.pi
        a2.plot(s, np.degrees(dh), color=color, label=label)
    sg = np.asarray(sigma, dtype=float)
    a1.fill_between(s, 0, 1e3 * np.max(sg[:, :2], axis=1), color="tab:blue", alpha=0.15,
                    label="SLAM 1-sigma (marginal)")  # fmt: skip
    a2.fill_between(s, -np.degrees(sg[:, 2]), np.degrees(sg[:, 2]), color="tab:blue", alpha=0.15)
    a1.set_ylabel("position error (mm)")
    a2.set_ylabel("heading error (deg)")
    a2.set_xlabel("distance travelled (m)")
    a1.legend(fontsize=8)
    a1.set_title("pose error against the distance travelled")
    out = _save(fig, path)
    plt.close(fig)
    return out
