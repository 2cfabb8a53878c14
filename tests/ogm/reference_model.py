"""Slow, obviously correct reference of the cone kernel: the inverse sensor model
(:func:`ogm.sensor_model.inverse_sensor_model`) evaluated on every cell of the grid for
every cone, then Algorithm 1 with clamping, in NumPy; optionally with reflector shadowing
(docs/mapping.md): a free cell is left unchanged when the segment from the generator
towards it, sampled every half cell from one cell out, meets a cell of the evidence grid
``>= shadow_evidence`` closer than ``r + alpha / 2``."""

from __future__ import annotations

import math

import numpy as np

from gwcore.frames import wrap_angle
from ogm.grid import GridSpec
from ogm.sensor_model import FREE, OCCUPIED, UNKNOWN, inverse_sensor_model

Cone = tuple[float, float, float, list[float]]


def cone_model(
    grid: GridSpec, cone: Cone, **model: float | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Increment and state of every cell for one cone, and the cells' ranges r."""
    x, y, th, ranges = cone
    xc, yc = grid.cell_centres()
    dx, dy = xc - x, yc - y
    r = np.sqrt(dx * dx + dy * dy)
    phi = wrap_angle(np.arctan2(dy, dx) - th)
    inc, state = inverse_sensor_model(r, phi, ranges, **model)  # type: ignore[arg-type]
    return inc, state, r


def shadowed(
    grid: GridSpec,
    cone: Cone,
    r: np.ndarray,
    evidence: np.ndarray,
    thr: float,
    h: float,
    turn: float = 0.0,
) -> np.ndarray:
    """Cells whose segment from the apex meets evidence >= thr at a sample s < r + h
    (samples s = res, 1.5 res, 2 res, ...; outside the grid nothing blocks). ``turn``
    (rad) rotates each cell's direction about the apex (for tests of the binning)."""
    x, y, _, _ = cone
    xc, yc = grid.cell_centres()
    res = grid.resolution
    ny, nx = grid.shape
    with np.errstate(invalid="ignore", divide="ignore"):
        ux, uy = (xc - x) / r, (yc - y) / r
    c, s_ = math.cos(turn), math.sin(turn)
    ux, uy = c * ux - s_ * uy, s_ * ux + c * uy
    out = np.zeros(r.shape, dtype=bool)
    s = res
    s_max = float(np.max(r, initial=0.0)) + h
    while s < s_max:
        live = (s < r + h) & ~out
        ix = np.floor((x + s * ux - grid.origin[0]) / res)
        iy = np.floor((y + s * uy - grid.origin[1]) / res)
        inside = live & (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        hit = np.zeros(r.shape, dtype=bool)
        hit[inside] = evidence[iy[inside].astype(int), ix[inside].astype(int)] >= thr
        out |= hit
        s += 0.5 * res
    return out


def reference_evidence(
    grid: GridSpec, cones: list[Cone], *, l0: float = 0.0, **model: float | None
) -> np.ndarray:
    """Shadow pass 1: float32 sum of every cone's occupied increments (cone order)."""
    ev = np.zeros(grid.shape, dtype=np.float32)
    for cone in cones:
        inc, state, _ = cone_model(grid, cone, **model)
        occ = state == OCCUPIED
        ev[occ] = (ev[occ].astype(np.float64) + inc[occ]).astype(np.float32)
    return ev


def reference_map(
    grid: GridSpec,
    cones: list[Cone],
    *,
    beta: float,
    z_max: float,
    alpha: float,
    sigma: float,
    l_occ: float,
    l_free: float,
    l0: float,
    lmin: float,
    lmax: float,
    no_echo_range: float | None = None,
    shadow_evidence: float | None = None,
    evidence: np.ndarray | None = None,
) -> tuple[np.ndarray, int]:
    """Log-odds (ny, nx) float32 and number of cell updates for cones (x, y, theta, ranges).

    ``shadow_evidence`` given: reflector shadowing against ``evidence`` (default
    :func:`reference_evidence` of the cones)."""
    model = dict(
        beta=beta, z_max=z_max, alpha=alpha, sigma=sigma, l_occ=l_occ, l_free=l_free,
        no_echo_range=no_echo_range,
    )  # fmt: skip
    if shadow_evidence is not None and evidence is None:
        evidence = reference_evidence(grid, cones, **model)
    lo = grid.zeros(l0)
    n = 0
    for cone in cones:
        inc, state, r = cone_model(grid, cone, **model)
        if shadow_evidence is not None:
            assert evidence is not None
            free = state == FREE
            state[free & shadowed(grid, cone, r, evidence, shadow_evidence, 0.5 * alpha)] = UNKNOWN
        hit = state != UNKNOWN
        new = np.clip(lo.astype(np.float64) + inc - l0, lmin, lmax).astype(np.float32)
        lo = np.where(hit, new, lo)
        n += int(hit.sum())
    return lo, n
