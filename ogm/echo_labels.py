"""Echo labels: what each echo of the table is taken to be (docs/mapping.md, section 2b).

The map's echo table carries one ``label`` per echo (int8). The labels come from the
data alone (ranges, directions, believed poses, amplitudes):

- :data:`WALL` (0): a first-order echo that supports a wall of the map;
- :data:`MULTIPLE` (1): its range is a combination of the same (pose, arrangement)'s
  first-order ranges on both sides, a reverberation through the robot's own position
  (:func:`label_multiples`), or it lines up with others as a "wall" stronger than a
  free edge (:mod:`ogm.wall_model`);
- :data:`OCCLUDED` (2): an opaque wall of the map lies on its path, before it (an SH
  wave does not pass a free edge);
- :data:`POINT` (3): it supports a point reflector (a corner, a vertex diffraction):
  the echoes are explained better by one point than by one line;
- :data:`UNEXPLAINED` (4): a first-order candidate that no wall and no point explains,
  or that supported a line the forward check refused;
- :data:`CONVERTED` (5): it arrives less than :data:`CONVERTED_LEAD` before an echo of
  the same beam at least :data:`CONVERTED_DROP` stronger: a corner's SH0 -> S0 -> SH0
  mode-converted echo, which the faster S0 leg brings 9-23 us ahead of the corner's own
  echo and about 13 dB below it (docs/physics.md, 4a; README), not a reflector at its
  range (:func:`label_converted`); or it lines up as a weak oblique line at a corner
  of two free edges (:mod:`ogm.wall_model`);
- :data:`UNLABELLED` (-1): not classified (as extracted; maps of the cone model keep
  the labels of the wall model's classification, see :func:`ogm.build_map`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .echoes import EchoTable

__all__ = [
    "LABEL_NAMES",
    "MULTIPLE",
    "OCCLUDED",
    "POINT",
    "CONVERTED",
    "UNEXPLAINED",
    "UNLABELLED",
    "WALL",
    "label_converted",
    "label_multiples",
]

UNLABELLED = -1
WALL = 0
MULTIPLE = 1
OCCLUDED = 2
POINT = 3
UNEXPLAINED = 4
CONVERTED = 5
#: Name of each label code, as the docs and reports print them.
LABEL_NAMES = {
    UNLABELLED: "unlabelled",
    WALL: "wall",
    MULTIPLE: "multiple",
    OCCLUDED: "occluded",
    POINT: "point",
    UNEXPLAINED: "unexplained",
    CONVERTED: "converted",
}
#: s, largest lead of a converted echo over the stronger echo it precedes (the corner
#: echoes of docs/physics.md 4a lead by 9-23 us; 30 us covers them with the pulse).
CONVERTED_LEAD = 30e-6
#: Amplitude ratio by which the later echo must be stronger (6 dB; converted echoes are
#: about 13 dB below).
CONVERTED_DROP = 2.0
#: Most bounces on the opposite side of a predicted multiple (paths A-B-A, A-B-A-B, ...
#: up to 2 bounces there, i.e. orders 2 to 5).
MAX_OPPOSITE_BOUNCES = 2


def _is_multiple(z: float, same: list[float], opposite: list[float], tol: float) -> bool:
    """Whether range ``z`` (m) is ``i a + j b`` for a first-order range ``a`` on the
    echo's own side and ``b`` on the opposite side, ``j >= 1`` bounces opposite and
    ``i`` in ``{j, j + 1}`` on its own side (the path alternates sides and ends on the
    echo's side), within ``tol sqrt(i + j)``."""
    for b in opposite:
        for a in same:
            for j in range(1, MAX_OPPOSITE_BOUNCES + 1):
                for i in (j, j + 1):
                    if abs(z - (i * a + j * b)) <= tol * math.sqrt(i + j):
                        return True
    return False


def label_multiples(echoes: EchoTable, tol: float, z_max: float) -> NDArray[np.int8]:
    """Labels (int8, :data:`MULTIPLE` or :data:`UNEXPLAINED` = a first-order candidate,
    nothing else yet) of every echo, from the ranges of its own (pose, arrangement).

    A wave that reflects from an edge ``a`` ahead travels back past the robot to an edge
    ``b`` behind and returns: range ``a + b``, heard from behind; ``2a + b`` after one
    more bounce ahead, heard from ahead (the issue's ghost walls: hole side -> plate
    edge -> hole side). So each (pose, arrangement)'s echoes are taken nearest first;
    an echo whose range is such a combination (:func:`_is_multiple`) of the first-order
    ranges found so far on both sides is a multiple; any other is a first-order
    candidate and joins its side's list. Echoes at or beyond ``z_max`` (m) are
    :data:`UNEXPLAINED` and not used. ``tol`` (m) is the range tolerance per bounce.
    """
    n = len(echoes)
    labels = np.full(n, UNEXPLAINED, dtype=np.int8)
    key = echoes.pose.astype(np.int64) * (int(echoes.arrangement.max(initial=0)) + 1)
    key = key + echoes.arrangement
    order = np.lexsort((echoes.range, key))
    start = 0
    while start < n:
        stop = start
        while stop < n and key[order[stop]] == key[order[start]]:
            stop += 1
        first: dict[int, list[float]] = {1: [], -1: []}
        for k in order[start:stop]:
            z, side = float(echoes.range[k]), int(echoes.direction[k])
            if not z < z_max:
                continue
            if _is_multiple(z, first[side], first[-side], tol):
                labels[k] = MULTIPLE
            else:
                first[side].append(z)
        start = stop
    return labels


def label_converted(
    echoes: EchoTable, labels: NDArray[np.int8], group_velocity: float
) -> NDArray[np.int8]:
    """``labels`` with :data:`CONVERTED` where an echo not yet labelled otherwise
    (:data:`UNEXPLAINED`) arrives less than ``CONVERTED_LEAD`` (two-way range
    ``group_velocity CONVERTED_LEAD / 2``, m/s and s) before an echo of the same
    (pose, arrangement, direction) at least ``CONVERTED_DROP`` times stronger."""
    out = labels.copy()
    lead = 0.5 * group_velocity * CONVERTED_LEAD
    key = (echoes.pose.astype(np.int64) * (int(echoes.arrangement.max(initial=0)) + 1)
           + echoes.arrangement) * 2 + (echoes.direction > 0)  # fmt: skip
    order = np.lexsort((echoes.range, key))
    for a, b in zip(order[:-1], order[1:], strict=True):
        if key[a] != key[b] or out[a] != UNEXPLAINED:
            continue
        dz = float(echoes.range[b] - echoes.range[a])
        if 0.0 < dz <= lead and echoes.amplitude[b] >= CONVERTED_DROP * echoes.amplitude[a]:
            out[a] = CONVERTED
    return out
