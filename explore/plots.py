"""The figures of ``gwogm explore``: the strip of frames of the live map growing.

matplotlib is imported only inside the function that draws (docs/design.md, Imports).
"""

from __future__ import annotations

import os

import numpy as np
from numpy.typing import NDArray

from gwcore.atomic import atomic_path
from ogm.grid import GridSpec

__all__ = ["write_frames"]


def write_frames(
    frames: list[tuple[int, NDArray[np.int8]]],
    grid: GridSpec,
    poses: NDArray[np.float64],
    path: str | os.PathLike[str],
    *,
    dpi: int = 110,
) -> None:
    """One panel per frame: the live map after pose ``i`` (white free, black occupied,
    grey unknown; :func:`ogm.grid.classify` values) with the believed path so far in
    blue and the robot as a dot; axes in metres."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    n = max(1, len(frames))
    x0, y0, x1, y1 = grid.extent
    fig, axes = plt.subplots(1, n, figsize=(3.0 * n, 3.0 * (y1 - y0) / (x1 - x0) + 0.5))
    axes = np.atleast_1d(axes)
    for ax, (i, cls) in zip(axes, frames, strict=False):
        img = np.full(cls.shape, 0.5)
        img[cls == 0] = 1.0
        img[cls == 1] = 0.0
        ax.imshow(img, cmap="gray", vmin=0, vmax=1, origin="lower", extent=(x0, x1, y0, y1),
                  interpolation="nearest")  # fmt: skip
        ax.plot(poses[: i + 1, 0], poses[: i + 1, 1], color="tab:blue", lw=0.8)
        ax.plot(poses[i, 0], poses[i, 1], "o", color="tab:orange", ms=3)
        ax.set_title(f"pose {i + 1}", fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_aspect("equal")
    fig.tight_layout()
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
