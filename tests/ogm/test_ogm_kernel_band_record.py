"""The update pass replays the occupied band cells that the evidence pass recorded
(ogm._kernel.occupied_evidence, apply_cones) instead of computing them again: the map
must be bit for bit the one computed without the record (which
test_ogm_shadowing.py checks against the NumPy reference), also for rows whose record
overflows and for cones split over several kernel calls."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_ogm_shadowing import _params, _random_cones

import ogm.mapping as mapping
from ogm.grid import GridSpec
from ogm.mapping import apply_cones_to_grid, occupied_evidence


def _both(grid, cones, p):
    """(map, count) with the record (evidence computed inside) and without it (the same
    evidence given, so the update computes the bands)."""
    lo_rec = grid.zeros(p.l0)
    n_rec = apply_cones_to_grid(lo_rec, grid, cones, p)
    lo = grid.zeros(p.l0)
    n = apply_cones_to_grid(lo, grid, cones, p, evidence=occupied_evidence(grid, cones, p))
    return lo_rec, n_rec, lo, n


@pytest.mark.parametrize(("seed", "beta_deg"), [(0, 8.0), (1, 12.0), (2, 30.0)])
def test_replayed_bands_are_bit_identical(seed, beta_deg):
    rng = np.random.default_rng(200 + seed)
    p = _params(math.radians(beta_deg), shadow_evidence=1.5)
    grid = GridSpec((-0.1, -0.05), 0.002, (300, 380))
    _, cones = _random_cones(rng, 150, p.z_max)
    lo_rec, n_rec, lo, n = _both(grid, cones, p)
    assert n_rec == n
    assert np.array_equal(lo_rec.view(np.uint32), lo.view(np.uint32))
    assert (lo > 0).sum() > 500  # the bands did update cells


def test_overflowing_rows_and_chunks_are_bit_identical(monkeypatch):
    """A record too small for most rows (they compute their bands again) and cones
    spread over several kernel calls (the record's cone numbers are offset)."""
    monkeypatch.setattr(mapping, "_BAND_RECORD_PER_COLUMN", 0.2)
    monkeypatch.setattr(mapping, "_SHADOW_CHUNK", 37)
    rng = np.random.default_rng(9)
    p = _params(math.radians(12.0), shadow_evidence=1.5)
    grid = GridSpec((-0.1, -0.05), 0.002, (300, 380))
    _, cones = _random_cones(rng, 150, p.z_max)
    _, rec = mapping._evidence(grid, cones, p, record=True)
    n_rows = rec[3]
    assert (n_rows < 0).any() and (n_rows > 0).any()  # both kinds of rows occur
    lo_rec, n_rec, lo, n = _both(grid, cones, p)
    assert n_rec == n
    assert np.array_equal(lo_rec.view(np.uint32), lo.view(np.uint32))
