"""The map as a picture (PNG); the only module of :mod:`ogm` that imports matplotlib
(inside :func:`write_png`, with the non-interactive Agg backend).

Cells are classified by :func:`ogm.grid.classify`; grid row 0 is drawn at the bottom.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from .grid import classify

if TYPE_CHECKING:
    from .dataset import Truth
    from .mapfile import OccupancyMap

__all__ = ["write_png"]


def write_png(
    m: OccupancyMap,
    path: str | os.PathLike[str],
    *,
    truth: Truth | None = None,
    dpi: int = 150,
) -> None:
    """White free, black occupied, grey unknown; axes in metres; truth reflectors drawn
    as thin red lines when ``truth`` is given."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    cls = classify(m.log_odds)
    img = np.full(cls.shape, 0.5)
    img[cls == 0] = 1.0
    img[cls == 1] = 0.0
    x0, y0, x1, y1 = m.grid.extent
    fig, ax = plt.subplots(figsize=(8, 8 * (y1 - y0) / max(x1 - x0, 1e-9) + 0.6))
    ax.imshow(
        img, cmap="gray", vmin=0, vmax=1, origin="lower", extent=(x0, x1, y0, y1),
        interpolation="nearest",
    )  # fmt: skip
    if truth is not None and truth.reflectors:
        r = truth.reflectors
        for a, b, c, d in zip(r["x0"], r["y0"], r["x1"], r["y1"], strict=True):
            ax.plot([a, c], [b, d], color="tab:red", lw=0.6, alpha=0.8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.set_title("occupancy (white free, black occupied, grey unknown)", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.fspath(path), dpi=dpi)
    plt.close(fig)
