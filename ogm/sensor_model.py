"""Inverse sensor model: the corrected Algorithm 2 of the paper (docs/mapping.md).

For a cell at distance ``r`` from the generator and angle
``phi = wrap(atan2(yi - y, xi - x) - theta_beam)`` from the beam axis, and the echo ranges
``z_1 < z_2 < ...`` of one direction (those with ``z_k < z_max``; none = "no echo"):

- unknown (no change) if ``|phi| > beta`` or ``r > R`` (``R`` below), or ``r == 0``;
- occupied if ``|r - z_k| < alpha / 2`` for some k, increment
  ``l_occ * exp(-phi^2 / (2 sigma^2))`` (once, even where two bands overlap);
- otherwise, if ``r <= min(z_max, z_1 + alpha / 2)`` (``z_max`` with no echo): free,
  increment ``-l_free * ((z_max - r) / z_max + (beta - |phi|) / beta) / 2``;
- otherwise unknown. ``R`` is the largest of that free limit and ``z_k + alpha / 2``.
  With no echo the free limit is ``z_max`` (or ``no_echo_range`` when given).

Two echoes in a direction: the nearer echo's free region stops at it; the far echo adds
its occupied band only. Sweeping free space through the first reflector would erase it
(SH waves do not pass an edge; a second echo beyond it comes from the far side of a hole,
a multiple reflection or the opposite wall seen through a corridor).

The paper's printed Algorithm 2 subtracts the beam direction twice (lines 2 and 3),
writes ``theta`` where it means the cell angle ``phi`` (line 8) and returns probabilities
that Algorithm 1 adds as log-odds; the scale factors ``l_occ`` and ``l_free`` make both
branches log-odds.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["inverse_sensor_model", "UNKNOWN", "FREE", "OCCUPIED"]

UNKNOWN, FREE, OCCUPIED = 0, 1, 2


def inverse_sensor_model(
    r: np.ndarray,
    phi: np.ndarray,
    ranges: Sequence[float],
    *,
    beta: float,
    z_max: float,
    alpha: float,
    sigma: float,
    l_occ: float,
    l_free: float,
    no_echo_range: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Evaluate the model on cells given by ``r`` (m) and ``phi`` (rad, wrapped).

    Parameters
    ----------
    r, phi : ndarray, same shape
        Cell distance from the generator and angle from the beam axis.
    ranges : sequence of float
        Echo ranges of this direction, m (any order; those >= z_max are ignored).
    no_echo_range : float or None
        m, free range of a cone without echoes; None = z_max (docs/mapping.md).

    Returns
    -------
    inc : ndarray float64
        Log-odds increment (0 where unknown).
    state : ndarray int8
        UNKNOWN, FREE or OCCUPIED per cell.
    """
    r = np.asarray(r, dtype=np.float64)
    phi = np.asarray(phi, dtype=np.float64)
    h = 0.5 * alpha
    zs = sorted(float(z) for z in ranges if z < z_max)
    in_cone = (np.abs(phi) <= beta) & (r > 0)
    occ = np.zeros(r.shape, dtype=bool)
    for z in zs:
        occ |= np.abs(r - z) < h
    occ &= in_cone
    if zs:
        r_free = min(z_max, zs[0] + h)
    else:
        r_free = z_max if no_echo_range is None else min(z_max, no_echo_range)
    free = in_cone & ~occ & (r <= r_free)
    inc = np.zeros(r.shape, dtype=np.float64)
    inc[occ] = l_occ * np.exp(-(phi[occ] ** 2) / (2.0 * sigma**2))
    inc[free] = -l_free * ((z_max - r[free]) / z_max + (beta - np.abs(phi[free])) / beta) / 2.0
    state = np.full(r.shape, UNKNOWN, dtype=np.int8)
    state[free] = FREE
    state[occ] = OCCUPIED
    return inc, state
