"""The map as a picture (PNG); the only module of :mod:`ogm` that imports matplotlib
(inside :func:`write_png`, with the non-interactive Agg backend).

Cells are classified by :func:`ogm.grid.classify`; grid row 0 is drawn at the bottom. A
grid with more than twice as many cells across as the picture has pixels is drawn in
blocks, at most one per pixel, each showing its darkest cell (:func:`darkest_blocks`):
a wall one cell wide stays drawn, and the colour mapping and resampling of millions of
cells (the 4000 x 4000 cells of an explored plate's map at 1 mm) is not paid for
pixels nobody sees.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from .grid import classify

if TYPE_CHECKING:
    from .dataset import Truth
    from .mapfile import OccupancyMap

__all__ = ["write_png", "darkest_blocks", "fit_to_pixels"]


def darkest_blocks(img: np.ndarray, cells: int) -> tuple[np.ndarray, int]:
    """``img`` ((ny, nx) grey levels, 0 black) in square blocks of ``k`` x ``k`` cells,
    the least ``k`` that leaves at most ``cells`` blocks along either side, each block
    the darkest of its cells; the last row and column of blocks are padded with the
    edge cells. Returns (blocks, k); ``k`` is 1 and ``img`` returned as is when it
    already fits.

    >>> b, k = darkest_blocks(np.array([[1.0, 1.0, 0.0], [1.0, 0.5, 1.0]]), 2)
    >>> k, b.tolist()
    (2, [[0.5, 0.0]])
    """
    ny, nx = img.shape
    k = max(1, -(-max(ny, nx) // max(1, cells)))
    if k == 1:
        return img, 1
    padded = np.pad(img, ((0, -ny % k), (0, -nx % k)), mode="edge")
    by, bx = padded.shape[0] // k, padded.shape[1] // k
    return padded.reshape(by, k, bx, k).min(axis=(1, 3)), k


def fit_to_pixels(
    img: np.ndarray, origin: tuple[float, float], resolution: float, pixels: int
) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """The grey levels ``img`` of a grid (``origin`` m, ``resolution`` m) for a picture
    ``pixels`` wide, and their extent (x0, x1, y0, y1) m for ``imshow``: as they are,
    unless the grid has more than twice ``pixels`` cells along a side; then in
    :func:`darkest_blocks` of at most ``pixels`` blocks (the extent may reach a few
    cells beyond the grid's, where the last blocks are padded)."""
    k = 1
    if max(img.shape) > 2 * pixels:  # a block per pixel at most: the resampling drops none
        img, k = darkest_blocks(img, pixels)
    x0, y0 = (float(v) for v in origin)
    side = k * resolution
    return img, (x0, x0 + img.shape[1] * side, y0, y0 + img.shape[0] * side)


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
    img = np.full(cls.shape, 0.5, dtype=np.float32)
    img[cls == 0] = 1.0
    img[cls == 1] = 0.0
    x0, y0, x1, y1 = m.grid.extent
    width = 8.0  # inches
    img, shown = fit_to_pixels(img, m.grid.origin, m.grid.resolution, int(width * dpi))
    fig, ax = plt.subplots(figsize=(width, width * (y1 - y0) / max(x1 - x0, 1e-9) + 0.6))
    ax.imshow(
        img, cmap="gray", vmin=0, vmax=1, origin="lower", extent=shown,
        interpolation="nearest",
    )  # fmt: skip
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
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
