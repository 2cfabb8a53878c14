"""The map picture of a grid with more cells than pixels (ogm.plots.darkest_blocks,
fit_to_pixels).

Outside truth: grids built by hand, whose blocks are counted by hand: a grid of
5000 x 5000 cells for a picture 1200 pixels wide is drawn in blocks of
ceil(5000 / 1200) = 5 cells, 1000 per side; a wall one cell wide falls in one block
row, which shows it, where taking every 5th cell (what a nearest-neighbour resampling
does) misses it unless the wall's row is a multiple of 5."""

from __future__ import annotations

import numpy as np

from ogm.plots import darkest_blocks, fit_to_pixels


def test_a_wall_one_cell_wide_stays_in_the_picture() -> None:
    img = np.ones((5000, 5000), dtype=np.float32)  # free
    img[2501, 100:4900] = 0.0  # a wall along row 2501
    img[:, 4000] = 0.5  # an unknown column
    blocks, k = darkest_blocks(img, 1200)
    assert k == 5 and blocks.shape == (1000, 1000)
    assert (blocks[500, 20:980] == 0.0).all()  # 2501 // 5 = 500
    assert (blocks[499] > 0).all() and (blocks[501] > 0).all()
    assert (blocks[:, 800] == np.where(np.arange(1000) == 500, 0.0, 0.5)).all()
    assert (img[::5, ::5] > 0).all()  # every 5th row: the wall is lost


def test_the_extent_covers_the_padded_blocks() -> None:
    img = np.ones((10, 3000))
    img[9, 2999] = 0.0  # the last cell, in the padded last block
    out, extent = fit_to_pixels(img, (1.0, 2.0), 0.001, 1000)
    assert out.shape == (4, 1000)  # k = 3: rows 10 -> 12 padded
    assert out[3, 999] == 0.0 and out.min() == 0.0 and (out == 0.0).sum() == 1
    np.testing.assert_allclose(extent, (1.0, 4.0, 2.0, 2.012))


def test_a_grid_that_fits_is_drawn_cell_by_cell() -> None:
    img = np.random.default_rng(0).random((1300, 2000))
    out, extent = fit_to_pixels(img, (-0.5, 0.25), 0.002, 1000)
    assert out is img
    np.testing.assert_allclose(extent, (-0.5, 3.5, 0.25, 2.85))
