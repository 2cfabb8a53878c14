"""SH0 -> S0 -> SH0 mode-converted paths between two free edges (issue 7).

At a traction-free edge an SH0 ray partly converts to S0 (:mod:`gwsim.reflection`). The
S0 ray (plate velocity ``c_S0 = c_T sqrt(2/(1 - nu))``, faster) can meet a second edge and
convert back to SH0, which the PPM receiver reads like any SH0 echo. There is no image
source for such a path; it is the stationary point of the travel time

    T(P1, P2) = |S - P1| / c_T + |P1 - P2| / c_S0 + |P2 - R| / c_T,

P1 on edge a (SH0 -> S0), P2 on edge b (S0 -> SH0) (Fermat's principle). T is a sum of
norms of affine functions of the two arc-length parameters, hence convex: on the two
edge *lines* it has one minimum, found by damped Newton (:func:`stationary_path`). Its
stationarity conditions are Snell's law at both points,
``sin(theta1)/c_T = sin(i1)/c_S0`` and ``sin(i2)/c_S0 = sin(theta2)/c_T`` (angles from the
edge normals). A stationary point with an S0 leg of non-zero length exists only below the
critical angle ``asin(c_T/c_S0)`` (36.6 deg at nu = 0.29) at P1; beyond it the minimum
degenerates to the corner ``P1 = P2`` and no converted ray exists. The reverse order (a
and b swapped) is a different path and is searched as well. A path counts if both points
lie on their segments, every leg stays in the plate (as :mod:`gwsim.paths`) and the edges
are met from the plate side.

Coefficients (:func:`sh0_to_s0`, :func:`s0_to_sh0`). Plane-stress free edge = plane-strain
free surface with ``alpha = c_S0``, ``beta = c_T`` (K. Aki and P. G. Richards,
*Quantitative Seismology*, 2nd ed., 2002, eq. 5.32 / Table 5.1, SV -> P and P -> SV). Here
they are written for explicit polarisations, so that the product of the two is the
physical converted amplitude: an SH0 ray of direction d has displacement ``A rot90(d)``
(the transverse convention of :func:`gwsim.transducer.pair_terms`), an S0 ray ``B d``.
In the local frame of an edge, x along the outward normal and y = rot90(x) (the segment
direction of a boundary, plate on its left), with signed ``p = d_SH . y = sin(theta)`` and
``q = d_S0 . y = sin(i)`` (``q = a p``, ``a = c_S0/c_T``), and ``D = (1 - 2p^2)^2 + 4 p^2
cos(i) cos(theta) / a``:

    B / A (SH0 -> S0) = 4 p cos(theta) (1 - 2p^2) / (a D)          (Aki & Richards' SV->P)
    A / B (S0 -> SH0) = -4 p cos(i) (1 - 2p^2) / D                   (-(Aki & Richards' P->SV))

(the sign of the second is that of the transverse convention; both are checked against a
direct solve of the traction-free conditions in tests/gwsim/test_conversion.py). Energy:
``|R_pp|^2 + |R_ps|^2 cos(theta) / (a cos i) = 1`` for S0 incidence; reciprocity:
``R_ps / R_sp = -a cos(i) / cos(theta)`` (equal energy-normalised coefficients).

Spreading (:func:`spreading_length`). A 2D ray tube through a plane interface keeps its
footprint on the interface; its perpendicular width scales by ``cos(out)/cos(in)`` and its
angular width by ``(c_out/c_in) cos(in)/cos(out)`` (differentiated Snell's law). So a
wavefront of radius ``rho`` leaves with radius ``rho (c_in/c_out) cos^2(out)/cos^2(in)``
(derived here in 2D; the general form is the interface transformation of the wavefront
curvature in V. Červený, *Seismic Ray Theory*, 2001, ch. 4). With the plane-wave
displacement coefficients taking the amplitude across each interface, the amplitude at R
is ``C / sqrt(L_s)`` times the source's 2D law, where

    L_s = l1 + l2 a cos^2(theta1)/cos^2(i1) + l3 cos^2(theta1) cos^2(i2) / (cos^2(i1) cos^2(theta2))

is the spreading length in SH0 units (``L_s = l1 + l2 + l3`` for a = 1 and equal angles).
Checked against a brute-force ray tube with the energy flux of the plane-wave energy
coefficients (tests/gwsim/test_conversion.py). The phase is that of the travel time,
``exp(-i k_T L_eq)`` with ``L_eq = l1 + l2/a + l3 = c_T T``.

The synthesis (:mod:`gwsim.synthesis`) sums a converted path over the (2P)^2 pairs of PPM
line forces like every other path (near field, issue 7), but each pair gets its *own*
converted ray (:func:`converted_pair_terms`: the stationary path between the two forces on
the same two edge lines), with its own C, L_s, travel length and polarisation, and the
2D line-source Green's function of the SH0 source (``sqrt(k) exp(i pi/4)``, no caustic
since L_s > 0, so no extra phase). A far-field form (one ray, PPM directivity at its
departure and arrival angles, ``1/sqrt(L_s)``) would be simpler but is not accurate
enough here: the corner paths are 0.5-0.7 m long, inside the 0.9 m Fresnel distance of
the 15 cm array, the same reason the specular paths use the pair sum; a straight-path
pair sum of length L_eq, tried first, was within 0.01 dB / 0.4 us of the per-pair rays
for the strong paths but off by tens of degrees for paths seen in the PPM side lobes
(tests/gwsim/test_conversion.py checks the per-pair sum against a brute-force one). SH1
and higher do not convert this way (their conversion is to Lamb modes, not modelled).

Units: metres, radians, seconds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ._paths_kernel import (
    _blocked,
    _leg_crossings,
    _on_wetted_side,
    _room_paths,
)

__all__ = [
    "Conversion",
    "conversion_coefficient",
    "converted_pair_terms",
    "s0_to_sh0",
    "sh0_to_s0",
    "spreading_length",
    "stationary_path",
    "trace_conversions",
]


@dataclass(frozen=True, slots=True)
class Conversion:
    """Central ray of an SH0 -> S0 -> SH0 converted path (:mod:`gwsim.conversion`).

    Attributes
    ----------
    p1 : float
        Signed sine of the SH0 ray at the first edge (P1) along its direction (p0 -> p1),
        dimensionless.
    q2 : float
        Signed sine of the S0 ray at the second edge (P2) along its direction, likewise.
    l1, l2, l3 : float, m
        Leg lengths: SH0 source -> P1, S0 P1 -> P2, SH0 P2 -> receiver.
    spreading : float, m
        2D spreading length in SH0 units (:func:`gwsim.conversion.spreading_length`).
    """

    p1: float
    q2: float
    l1: float
    l2: float
    l3: float
    spreading: float

    @property
    def geometric_length(self) -> float:
        """Length of the three legs, ``l1 + l2 + l3``, m (what attenuation acts on)."""
        return self.l1 + self.l2 + self.l3


#: Newton iterations of :func:`stationary_path` (quadratic convergence: ~5-8 are used).
MAX_ITER = 60
#: Gradient tolerance of the stationary point, s/m x c_T (dimensionless: sines).
GRAD_TOL = 1e-11
#: An S0 leg shorter than this (m) is the degenerate corner minimum, not a converted ray.
MIN_S0_LEG = 1e-6
#: Largest shrink of the S0 leg per Newton step (see :func:`_solve`).
KINK_SHRINK = 0.25


def _pq(p: ArrayLike, a: float) -> tuple[NDArray[np.float64], ...]:
    pp = np.asarray(p, dtype=np.float64)
    q = a * pp
    if np.any(np.abs(q) >= 1.0):
        raise ValueError("S0 is evanescent: |sin(i)| = c_S0/c_T |sin(theta)| must be < 1")
    cos_t = np.sqrt(1.0 - pp * pp)
    cos_i = np.sqrt(1.0 - q * q)
    den = (1.0 - 2.0 * pp * pp) ** 2 + 4.0 * pp * pp * cos_i * cos_t / a
    return pp, cos_t, cos_i, den


def sh0_to_s0(p: ArrayLike, a: float) -> NDArray[np.float64]:
    """SH0 -> S0 displacement ratio ``B/A`` at a free edge, transverse convention.

    Parameters
    ----------
    p : array_like
        Signed ``sin(theta)`` of the incident SH0 ray along the edge direction (local y),
        ``|p| < c_T/c_S0`` (below the critical angle).
    a : float
        ``c_S0 / c_T`` (> 1).

    Returns
    -------
    ndarray of float: ``4 p cos(theta) (1 - 2p^2) / (a D)`` (Aki & Richards SV -> P);
    odd in p.
    """
    pp, cos_t, _, den = _pq(p, a)
    return np.asarray(4.0 * pp * cos_t * (1.0 - 2.0 * pp * pp) / (a * den))


def s0_to_sh0(q: ArrayLike, a: float) -> NDArray[np.float64]:
    """S0 -> SH0 displacement ratio ``A/B`` at a free edge, transverse convention.

    Parameters
    ----------
    q : array_like
        Signed ``sin(i)`` of the incident S0 ray along the edge direction (local y).
    a : float
        ``c_S0 / c_T``.

    Returns
    -------
    ndarray of float: ``-4 p cos(i) (1 - 2p^2) / D`` with ``p = q/a`` (minus Aki &
    Richards' P -> SV in their polarisation convention).
    """
    qq = np.asarray(q, dtype=np.float64)
    pp, _, cos_i, den = _pq(qq / a, a)
    return np.asarray(-4.0 * pp * cos_i * (1.0 - 2.0 * pp * pp) / den)


def conversion_coefficient(p1: ArrayLike, q2: ArrayLike, a: float) -> NDArray[np.float64]:
    """Product ``(B/A)(p1) (A/B)(q2)``: SH0 amplitude out per SH0 amplitude in (transverse
    convention, :func:`sh0_to_s0`, :func:`s0_to_sh0`)."""
    return np.asarray(sh0_to_s0(p1, a) * s0_to_sh0(q2, a))


@njit(cache=True)
def _spreading(l1, l2, l3, cos2_t1, cos2_i1, cos2_i2, cos2_t2, a):
    """The spreading length ``L_s`` (m, SH0 units) from the legs and the squared cosines.

    The one form of the formula of the module docstring, on scalars (the numba kernels call
    it; :func:`spreading_length` maps it over arrays). ``l1, l2, l3`` in m; ``cos2_t1,
    cos2_i1`` the squared cosines of the SH0 and S0 angles at P1, ``cos2_i2, cos2_t2`` of
    the S0 and SH0 angles at P2 (dimensionless); ``a = c_S0/c_T``. Each caller squares the
    cosines it has (the pair kernel its square roots), so each keeps the rounding of its own
    inputs.
    """
    return l1 + l2 * a * cos2_t1 / cos2_i1 + l3 * cos2_t1 * cos2_i2 / (cos2_i1 * cos2_t2)


@njit(cache=True)
def _spreading_from_sines(l1, l2, l3, p1, q2, a):
    """:func:`_spreading` from the sines ``p1 = sin(theta1)`` and ``q2 = sin(i2)`` (Snell:
    ``sin(i1) = a p1``, ``sin(theta2) = q2 / a``)."""
    return _spreading(
        l1, l2, l3, 1.0 - p1**2, 1.0 - (a * p1) ** 2, 1.0 - q2**2, 1.0 - (q2 / a) ** 2, a
    )


def spreading_length(
    l1: ArrayLike, l2: ArrayLike, l3: ArrayLike, p1: ArrayLike, q2: ArrayLike, a: float
) -> NDArray[np.float64]:
    """2D spreading length ``L_s`` (m, SH0 units) of an SH0 -> S0 -> SH0 path.

    Parameters
    ----------
    l1, l2, l3 : array_like, m
        SH0 leg to P1, S0 leg P1 -> P2, SH0 leg P2 -> receiver.
    p1, q2 : array_like
        ``sin(theta1)`` (SH0 at P1) and ``sin(i2)`` (S0 at P2); signs do not matter.
    a : float
        ``c_S0 / c_T``.
    """
    args = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (l1, l2, l3, p1, q2)))
    flat = [x.ravel() for x in args]
    one: Any = _spreading_from_sines  # a numba dispatcher, called on scalars
    out = np.array([one(*v, float(a)) for v in zip(*flat, strict=True)], dtype=np.float64)
    return out.reshape(args[0].shape)


# ---- stationary path (numba) ---------------------------------------------------------------
@njit(cache=True)
def _solve(sx, sy, rx, ry, a0x, a0y, eax, eay, b0x, b0y, ebx, eby, n2, s, t):
    """Damped Newton for min T(s, t) (unit edge directions, arc lengths s and t).

    ``n2 = c_T / c_S0``; travel times in SH0 length units. Returns (s, t, |grad|,
    iterations)."""
    g1 = 0.0
    g2 = 0.0
    for it in range(MAX_ITER):
        px = a0x + s * eax
        py = a0y + s * eay
        qx = b0x + t * ebx
        qy = b0y + t * eby
        v1x = px - sx
        v1y = py - sy
        v2x = qx - px
        v2y = qy - py
        v3x = rx - qx
        v3y = ry - qy
        l1 = np.hypot(v1x, v1y)
        l2 = np.hypot(v2x, v2y)
        l3 = np.hypot(v3x, v3y)
        if l1 == 0.0 or l2 == 0.0 or l3 == 0.0:
            return s, t, np.inf, it
        u1a = (v1x * eax + v1y * eay) / l1
        u2a = (v2x * eax + v2y * eay) / l2
        u2b = (v2x * ebx + v2y * eby) / l2
        u3b = (v3x * ebx + v3y * eby) / l3
        g1 = u1a - n2 * u2a
        g2 = n2 * u2b - u3b
        gn = np.hypot(g1, g2)
        if gn < GRAD_TOL:
            return s, t, gn, it
        eab = eax * ebx + eay * eby
        h11 = (1.0 - u1a * u1a) / l1 + n2 * (1.0 - u2a * u2a) / l2
        h22 = n2 * (1.0 - u2b * u2b) / l2 + (1.0 - u3b * u3b) / l3
        h12 = -n2 * (eab - u2a * u2b) / l2
        det = h11 * h22 - h12 * h12
        if det > 0.0 and h11 > 0.0:
            ds = -(h22 * g1 - h12 * g2) / det
            dt = -(h11 * g2 - h12 * g1) / det
        else:  # not strictly convex here (collinear legs): gradient step
            ds = -g1 * l1
            dt = -g2 * l3
        t0 = l1 + n2 * l2 + l3
        step = 1.0
        for _ in range(60):
            # backtracking: T must not increase (convex, so a short enough step works),
            # and the S0 leg may shrink by at most KINK_SHRINK per step, so that an
            # iterate cannot jump onto the kink of T where the two edge lines cross (P1 =
            # P2), where Newton stalls; a minimum at the kink (no converted ray) is
            # still approached, geometrically, and reported as not converged.
            ns = s + step * ds
            nt = t + step * dt
            px = a0x + ns * eax
            py = a0y + ns * eay
            qx = b0x + nt * ebx
            qy = b0y + nt * eby
            m2 = np.hypot(qx - px, qy - py)
            tt = np.hypot(px - sx, py - sy) + n2 * m2 + np.hypot(rx - qx, ry - qy)
            if tt <= t0 + 1e-15 * t0 and m2 >= KINK_SHRINK * l2:
                break
            step *= 0.5
        s = s + step * ds
        t = t + step * dt
    return s, t, np.hypot(g1, g2), MAX_ITER


@njit(cache=True)
def trace_conversions(seg, weld, src, rec, max_length, a):
    """Every valid SH0 -> S0 -> SH0 path from ``src`` to each of ``rec`` (flat arrays).

    Parameters: ``seg``/``weld`` as :mod:`gwsim._paths_kernel`, ``max_length`` in SH0
    length units (``c_T x duration``), ``a = c_S0/c_T``. Returns ``(p_int, p_flt, c_seg,
    c_ang)``: per path ``p_int = [receiver, seg_a, seg_b, cross_offset, n_cross]``,
    ``p_flt = [L_eq, departure, arrival, p1, q2, l1, l2, l3, L_s, theta1, i2]``; the weld
    crossings of the two SH0 legs (segment, incidence) in ``c_seg``/``c_ang``.
    """
    n = seg.shape[0]
    m = rec.shape[0]
    n2 = 1.0 / a
    sx = src[0]
    sy = src[1]
    cap = 16
    P_i = np.empty((cap, 5), dtype=np.int64)
    P_f = np.empty((cap, 11))
    C_s = np.empty(16, dtype=np.int64)
    C_a = np.empty(16)
    c_seg = np.empty(2 * n + 1, dtype=np.int64)
    c_ang = np.empty(2 * n + 1)
    npth = 0
    ncr = 0
    for ia in range(n):
        if weld[ia]:
            continue
        if not _on_wetted_side(seg, weld, ia, sx, sy):
            continue
        la = np.hypot(seg[ia, 2] - seg[ia, 0], seg[ia, 3] - seg[ia, 1])
        eax = (seg[ia, 2] - seg[ia, 0]) / la
        eay = (seg[ia, 3] - seg[ia, 1]) / la
        for ib in range(n):
            if ib == ia or weld[ib]:
                continue
            lb = np.hypot(seg[ib, 2] - seg[ib, 0], seg[ib, 3] - seg[ib, 1])
            ebx = (seg[ib, 2] - seg[ib, 0]) / lb
            eby = (seg[ib, 3] - seg[ib, 1]) / lb
            if (
                abs(eax * eby - eay * ebx) < 1e-12
                and abs((seg[ib, 0] - seg[ia, 0]) * eay - (seg[ib, 1] - seg[ia, 1]) * eax) < 1e-12
            ):
                continue  # collinear edges: no S0 leg between them
            for r in range(m):
                rx = rec[r, 0]
                ry = rec[r, 1]
                if not _on_wetted_side(seg, weld, ib, rx, ry):
                    continue
                s, t, gn, _ = _solve(
                    sx, sy, rx, ry, seg[ia, 0], seg[ia, 1], eax, eay,
                    seg[ib, 0], seg[ib, 1], ebx, eby, n2, 0.5 * la, 0.5 * lb,
                )  # fmt: skip
                if not gn < 1e-9:
                    continue
                if s < 0.0 or s > la or t < 0.0 or t > lb:
                    continue
                px = seg[ia, 0] + s * eax
                py = seg[ia, 1] + s * eay
                qx = seg[ib, 0] + t * ebx
                qy = seg[ib, 1] + t * eby
                l1 = np.hypot(px - sx, py - sy)
                l2 = np.hypot(qx - px, qy - py)
                l3 = np.hypot(rx - qx, ry - qy)
                leq = l1 + n2 * l2 + l3
                if l2 < MIN_S0_LEG or leq > max_length:
                    continue
                if not (
                    _on_wetted_side(seg, weld, ia, qx, qy)
                    and _on_wetted_side(seg, weld, ib, px, py)
                ):
                    continue
                if _blocked(seg, weld, sx, sy, px, py, ia, -1):
                    continue
                if _blocked(seg, weld, px, py, qx, qy, ia, ib):
                    continue
                if _blocked(seg, weld, qx, qy, rx, ry, ib, -1):
                    continue
                # signed sines along the edge directions (local y = segment direction)
                p1 = ((px - sx) * eax + (py - sy) * eay) / l1
                q2 = ((qx - px) * ebx + (qy - py) * eby) / l2
                if abs(a * p1) >= 1.0:
                    continue
                ls = _spreading_from_sines(l1, l2, l3, p1, q2, a)
                nc = _leg_crossings(seg, weld, sx, sy, px, py, -1, ia, c_seg, c_ang, 0)
                nc = _leg_crossings(seg, weld, qx, qy, rx, ry, ib, -1, c_seg, c_ang, nc)
                P_i, P_f, C_s, C_a = _room_paths(P_i, P_f, C_s, C_a, npth, ncr, nc)
                P_i[npth, 0] = r
                P_i[npth, 1] = ia
                P_i[npth, 2] = ib
                P_i[npth, 3] = ncr
                P_i[npth, 4] = nc
                P_f[npth, 0] = leq
                P_f[npth, 1] = np.arctan2(py - sy, px - sx)
                P_f[npth, 2] = np.arctan2(ry - qy, rx - qx)
                P_f[npth, 3] = p1
                P_f[npth, 4] = q2
                P_f[npth, 5] = l1
                P_f[npth, 6] = l2
                P_f[npth, 7] = l3
                P_f[npth, 8] = ls
                P_f[npth, 9] = np.arcsin(min(abs(p1), 1.0))
                P_f[npth, 10] = np.arcsin(min(abs(q2), 1.0))
                C_s[ncr : ncr + nc] = c_seg[:nc]
                C_a[ncr : ncr + nc] = c_ang[:nc]
                ncr += nc
                npth += 1
    return P_i[:npth].copy(), P_f[:npth].copy(), C_s[:ncr].copy(), C_a[:ncr].copy()


def stationary_path(
    source: ArrayLike,
    receiver: ArrayLike,
    seg_a: ArrayLike,
    seg_b: ArrayLike,
    a: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Stationary point of the SH0 -> S0 -> SH0 travel time on the lines of two segments.

    Parameters
    ----------
    source, receiver : (2,) m
    seg_a, seg_b : (4,) m
        ``x0, y0, x1, y1`` of edge a (SH0 -> S0) and edge b (S0 -> SH0).
    a : float
        ``c_S0 / c_T``.

    Returns
    -------
    (P1, P2, |grad T| c_T): the points (not clipped to the segments) and the residual of
    the stationarity (Snell) conditions; the residual is large when no converted ray exists
    (beyond the critical angle the minimum is the corner of the two lines).
    """
    s_ = np.asarray(source, dtype=np.float64)
    r_ = np.asarray(receiver, dtype=np.float64)
    ga = np.asarray(seg_a, dtype=np.float64)
    gb = np.asarray(seg_b, dtype=np.float64)
    ea = ga[2:] - ga[:2]
    la = float(np.hypot(*ea))
    eb = gb[2:] - gb[:2]
    lb = float(np.hypot(*eb))
    ea, eb = ea / la, eb / lb
    s, t, gn, _ = _solve(
        s_[0], s_[1], r_[0], r_[1], ga[0], ga[1], ea[0], ea[1],
        gb[0], gb[1], eb[0], eb[1], 1.0 / a, 0.5 * la, 0.5 * lb,
    )  # fmt: skip
    return ga[:2] + s * ea, gb[:2] + t * eb, float(gn)


# ---- near field: one converted ray per pair of line forces ------------------------------
@njit(cache=True)
def _pair_terms_kernel(
    sx, sy, rx, ry, ux, uy, xm, a0x, a0y, eax, eay, b0x, b0y, ebx, eby, a, aperture
):
    """Pair terms of one converted path: for every (generator force m, receiver force n)
    the stationary path between ``S + xm[m] u`` and ``R + xm[n] u`` on the edge lines
    through (a0, ea) and (b0, eb) (unit directions; each solve starts at the central
    path's points a0, b0), and its PairTerms fields (see :func:`converted_pair_terms`).
    Row ``m * len(xm) + n``; pairs without a converted ray are zero."""
    nf = xm.shape[0]
    n2 = 1.0 / a
    npair = nf * nf
    amp = np.zeros(npair)
    dist = np.zeros(npair)
    s_tx = np.zeros(npair)
    s_rx = np.zeros(npair)
    fres = np.zeros(npair)
    w2 = aperture * aperture
    norm = 1.0 / (nf * nf)
    for m in range(nf):
        smx = sx + xm[m] * ux
        smy = sy + xm[m] * uy
        for k in range(nf):
            rnx = rx + xm[k] * ux
            rny = ry + xm[k] * uy
            s, t, gn, _ = _solve(
                smx, smy, rnx, rny, a0x, a0y, eax, eay, b0x, b0y, ebx, eby, n2, 0.0, 0.0
            )
            px = a0x + s * eax
            py = a0y + s * eay
            qx = b0x + t * ebx
            qy = b0y + t * eby
            l1 = np.hypot(px - smx, py - smy)
            l2 = np.hypot(qx - px, qy - py)
            l3 = np.hypot(rnx - qx, rny - qy)
            row = m * nf + k
            dx = (px - smx) / l1
            dy = (py - smy) / l1
            ax_ = (rnx - qx) / l3
            ay_ = (rny - qy) / l3
            s_tx[row] = dx * uy - dy * ux
            s_rx[row] = ax_ * uy - ay_ * ux
            p1 = dx * eax + dy * eay
            q2 = ((qx - px) * ebx + (qy - py) * eby) / l2
            if not (gn < 1e-9 and abs(a * p1) < 1.0 and l2 > MIN_S0_LEG):
                continue
            # coefficients (sh0_to_s0, s0_to_sh0) and spreading (spreading_length)
            c_t1 = np.sqrt(1.0 - p1 * p1)
            c_i1 = np.sqrt(1.0 - (a * p1) ** 2)
            den1 = (1.0 - 2.0 * p1 * p1) ** 2 + 4.0 * p1 * p1 * c_i1 * c_t1 / a
            r1 = 4.0 * p1 * c_t1 * (1.0 - 2.0 * p1 * p1) / (a * den1)
            pb = q2 / a
            c_t2 = np.sqrt(1.0 - pb * pb)
            c_i2 = np.sqrt(1.0 - q2 * q2)
            den2 = (1.0 - 2.0 * pb * pb) ** 2 + 4.0 * pb * pb * c_i2 * c_t2 / a
            r2 = -4.0 * pb * c_i2 * (1.0 - 2.0 * pb * pb) / den2
            ls = _spreading(l1, l2, l3, c_t1 * c_t1, c_i1 * c_i1, c_i2 * c_i2, c_t2 * c_t2, a)
            c_tx = dx * ux + dy * uy
            c_rx = ax_ * ux + ay_ * uy
            sign = 1.0 if (m + k) % 2 == 0 else -1.0
            ct2 = c_tx * c_tx
            cr2 = c_rx * c_rx
            k1 = w2 * (ct2 + cr2) / 12.0
            k2 = w2 * w2 * ((ct2 * ct2 + cr2 * cr2) / 180.0 + ct2 * cr2 / 36.0)
            amp[row] = sign * c_tx * c_rx * r1 * r2 / np.sqrt(ls) * norm
            dist[row] = l1 + l2 * n2 + l3 + k1 / (2.0 * ls)
            fres[row] = k2 / (8.0 * ls * ls)
    return amp, dist, s_tx, s_rx, fres


def _unfold(departure: float, conv: Conversion, a: float) -> tuple[NDArray[np.float64], ...]:
    """Central ray of a converted path rebuilt from its RayPath fields, source at 0.

    Returns (P1, e_a, P2, e_b, R): the conversion points, the edge directions (plate on
    their left: the SH0 ray arrives from the plate side) and the receiver."""
    p1, q2, l1, l2, l3 = conv.p1, conv.q2, conv.l1, conv.l2, conv.l3

    def rot(v: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array([-v[1], v[0]])

    d1 = np.array([np.cos(departure), np.sin(departure)])
    e_a = p1 * d1 + np.sqrt(1.0 - p1 * p1) * rot(d1)
    pt1 = l1 * d1
    t2 = a * p1
    d2 = t2 * e_a + np.sqrt(1.0 - t2 * t2) * rot(e_a)
    e_b = q2 * d2 + np.sqrt(1.0 - q2 * q2) * rot(d2)
    pt2 = pt1 + l2 * d2
    t3 = q2 / a
    d3 = t3 * e_b + np.sqrt(1.0 - t3 * t3) * rot(e_b)
    return pt1, e_a, pt2, e_b, pt2 + l3 * d3


def converted_pair_terms(
    departure: float,
    conv: Conversion,
    sensor_angle: float,
    *,
    wavelength: float,
    periods: int,
    aperture: float,
    a: float,
) -> tuple[NDArray[np.float64], ...]:
    """Line-force pair terms of one converted path, each pair on its own converted ray.

    The generator and receiver share the wave axis ``sensor_angle`` (world, rad); the
    central path (``RayPath.departure`` and ``RayPath.conversion``) fixes the two edge
    lines. For every pair of line forces (:func:`gwsim.transducer.force_positions`) the
    stationary path between them is found on those lines (:func:`stationary_path`) and
    contributes ``(-1)^(m+n) (u.d_dep)(u.d_arr) C / sqrt(L_s) exp(-i k L_eq)`` with its own
    coefficient product C (:func:`conversion_coefficient`), spreading length L_s and
    travel length L_eq; u is the sensor axis, d_dep / d_arr the ray directions at the two
    forces (transverse force read as transverse displacement, the convention of
    :func:`gwsim.transducer.pair_terms`). A pair without a converted ray (beyond the
    critical angle for that pair) contributes 0. The aperture enters as in
    :func:`gwsim.transducer.pair_terms` (sinc at each end, second-order phase spread over
    ``L_s``).

    Returns
    -------
    amp, dist, sin_tx, sin_rx, fresnel : (4 P^2,) arrays, the fields of
    :class:`gwsim.transducer.PairTerms` for this path (amp in m^-1/2, normalised by
    ``(2P)^2``, C included).
    """
    from .transducer import force_positions

    xm = force_positions(wavelength, periods)
    pt1, e_a, pt2, e_b, rec = _unfold(departure, conv, a)
    u = np.array([np.cos(sensor_angle), np.sin(sensor_angle)])
    out: tuple[NDArray[np.float64], ...] = _pair_terms_kernel(
        0.0, 0.0, rec[0], rec[1], u[0], u[1], xm, pt1[0], pt1[1], e_a[0], e_a[1],
        pt2[0], pt2[1], e_b[0], e_b[1], a, aperture,
    )  # fmt: skip
    return out
