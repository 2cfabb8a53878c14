"""Reflection of SH modes at a traction-free plate edge (docs/physics.md, section 4).

In-plane SH0 and S0 of a thin plate obey 2D plane-stress elasticity, which is formally
plane-strain elasticity with the P velocity replaced by the plate (S0) velocity
``c_S0 = c_T sqrt(2 / (1 - nu))``. A straight free edge is then a free surface, and an
SH0 ray (the "SV" wave of the 2D problem, particle motion in the plane, normal to the
ray) reflects as SH0 and converts to S0 ("P") following the free-surface formulas of
K. Aki and P. G. Richards, *Quantitative Seismology*, 2nd ed. (2002), eq. (5.32) and
Table 5.1 (for SV incidence), with ``alpha = c_S0``, ``beta = c_T``, ray parameter
``p = sin(j)/beta``, S angle j (= theta, from the edge normal) and S0 angle i
(``sin i = alpha p``):

    R_ss = -[(1/b^2 - 2p^2)^2 - 4 p^2 (cos i/a)(cos j/b)] / [(1/b^2 - 2p^2)^2
           + 4 p^2 (cos i/a)(cos j/b)]
    R_sp = 4 (b/a) p (cos j / b) (1/b^2 - 2 p^2) / [same denominator]

Sign convention (ours): **normal incidence gives R = +1**, i.e. the sign of Aki &
Richards' SV->SV coefficient is flipped so that the edge acts on the SH displacement like
a Neumann (hard) boundary, the same convention as :mod:`gwsim.diffraction`; Aki &
Richards' polarisation convention gives -1 at normal incidence for the same physics.

Time convention ``exp(i (omega t - k x))`` (that of the whole simulator). Beyond the
critical angle ``asin(c_T / c_S0)`` (36.6 deg at nu = 0.29) the S0 wave is evanescent and
``cos i = -i sqrt(sin(i)^2 - 1)`` so that it decays away from the edge in this convention
(Aki & Richards use ``exp(-i omega t)`` and take ``+i``; our phases are the complex
conjugates of theirs). Then ``|R_ss| = 1`` with a phase shift.

Energy: ``|R_ss|^2 + |R_sp|^2 (c_S0 cos i)/(c_T cos j) = 1`` below the critical angle.
For nu = 0.29, ``R_ss`` vanishes at theta = 28.86 deg (complete conversion to S0; see
:func:`free_edge_zero_angle`) and again at 36.17 deg, just below the critical angle;
``|R_ss| < 0.2`` over 26-36.5 deg.

SH1 and higher (:func:`free_edge_shn`): at normal incidence the free edge reflects SHn
exactly with R = +1 (the SHn field has only the displacement u_y parallel to the edge and
its only traction on the edge, sigma_xy = mu du_y/dx, vanishes for u_inc + u_ref). At
oblique incidence SHn converts to Lamb modes (its in-plane motion varies through the
thickness); that coupling is not modelled by this 2D model, so ``R = +1`` is used at every
angle: a documented limit.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

__all__ = [
    "s0_velocity",
    "free_edge_sh0",
    "free_edge_sh0_to_s0",
    "free_edge_energy_balance",
    "free_edge_critical_angle",
    "free_edge_zero_angle",
    "free_edge_shn",
]


def s0_velocity(c_t: float, nu: float) -> float:
    """Plate (plane-stress) S0 velocity ``c_T sqrt(2 / (1 - nu))``, m/s.

    Parameters
    ----------
    c_t : float
        Bulk shear velocity, m/s.
    nu : float
        Poisson's ratio, 0 <= nu < 0.5 (plane stress allows -1 < nu < 1).

    Returns
    -------
    float
        m/s (5371 m/s for c_T = 3200 m/s, nu = 0.29).
    """
    if not -1.0 < nu < 1.0:
        raise ValueError(f"Poisson's ratio must be in (-1, 1), got {nu!r}")
    return float(c_t * np.sqrt(2.0 / (1.0 - nu)))


def _terms(
    theta: ArrayLike, nu: float
) -> tuple[
    NDArray[np.complex128],
    NDArray[np.complex128],
    NDArray[np.float64],
    NDArray[np.complex128],
    float,
]:
    """Aki & Richards terms with beta = 1: (1 - 2p^2, 4p^2 cos i cos j / a, cos j, cos i, a)."""
    a = s0_velocity(1.0, nu)  # c_S0 / c_T
    th = np.asarray(theta, dtype=np.float64)
    p = np.sin(th)  # ray parameter times beta
    cos_j = np.cos(th)
    arg = 1.0 - (a * p) ** 2
    cos_i = np.where(arg >= 0.0, np.sqrt(np.abs(arg)) + 0j, -1j * np.sqrt(np.abs(arg)))
    q = 1.0 - 2.0 * p**2  # (1/b^2 - 2 p^2) b^2
    cross = 4.0 * p**2 * (cos_i / a) * cos_j
    return (
        np.asarray(q, dtype=np.complex128),
        np.asarray(cross, dtype=np.complex128),
        np.asarray(cos_j, dtype=np.float64),
        np.asarray(cos_i, dtype=np.complex128),
        a,
    )


def free_edge_sh0(theta: ArrayLike, nu: float) -> NDArray[np.complex128]:
    """SH0 -> SH0 reflection coefficient at a traction-free straight edge.

    Parameters
    ----------
    theta : array_like
        Incidence angle from the edge normal, rad, any shape; only |theta| matters and
        theta is taken in [0, pi/2] after ``abs`` (grazing at pi/2).
    nu : float
        Poisson's ratio.

    Returns
    -------
    ndarray of complex128, same shape as ``theta``
        +1 at normal incidence; ``|R| = 1`` beyond the critical angle.
    """
    th = np.abs(np.asarray(theta, dtype=np.float64))
    q, cross, _, _, _ = _terms(th, nu)
    return np.asarray((q**2 - cross) / (q**2 + cross), dtype=np.complex128)


def free_edge_sh0_to_s0(theta: ArrayLike, nu: float) -> NDArray[np.complex128]:
    """SH0 -> S0 converted displacement amplitude at a free edge (Aki & Richards SV->P).

    Parameters
    ----------
    theta : array_like
        Incidence angle from the edge normal, rad.
    nu : float
        Poisson's ratio.

    Returns
    -------
    ndarray of complex128, same shape as ``theta``
        Amplitude ratio (S0 displacement / incident SH0 displacement), sign as in Aki &
        Richards (P polarisation along the ray); beyond the critical angle it is the amplitude
        of the evanescent S0 field at the edge.
    """
    th = np.abs(np.asarray(theta, dtype=np.float64))
    q, cross, cos_j, _, a = _terms(th, nu)
    p = np.sin(th)
    return np.asarray(4.0 / a * p * cos_j * q / (q**2 + cross), dtype=np.complex128)


def free_edge_energy_balance(theta: ArrayLike, nu: float) -> NDArray[np.float64]:
    """Reflected + converted energy flux normal to the edge, per unit incident flux.

    ``|R_ss|^2 + |R_sp|^2 Re(c_S0 cos i) / (c_T cos j)``: 1 at every angle (the
    evanescent S0 carries no flux beyond the critical angle).

    Parameters
    ----------
    theta : array_like
        Incidence angle from the edge normal, rad (|theta| < pi/2).
    nu : float
        Poisson's ratio.

    Returns
    -------
    ndarray of float64, same shape as ``theta``.
    """
    th = np.abs(np.asarray(theta, dtype=np.float64))
    _, _, cos_j, cos_i, a = _terms(th, nu)
    rss = free_edge_sh0(th, nu)
    rsp = free_edge_sh0_to_s0(th, nu)
    return np.asarray(np.abs(rss) ** 2 + np.abs(rsp) ** 2 * a * cos_i.real / cos_j)


def free_edge_critical_angle(nu: float) -> float:
    """Critical angle ``asin(c_T / c_S0) = asin(sqrt((1 - nu)/2))``, rad (36.6 deg at 0.29)."""
    return float(np.arcsin(1.0 / s0_velocity(1.0, nu)))


def free_edge_zero_angle(nu: float) -> float:
    """Angle of complete SH0 -> S0 conversion (``R_ss = 0``) below the critical angle, rad.

    Found by Brent's method on the real numerator ``(1 - 2 p^2)^2 - 4 p^2 cos i cos j /
    a`` of :func:`free_edge_sh0`; returns the first zero (28.86 deg for nu = 0.29; a second
    one lies at 36.17 deg, just below the critical angle). Raises ``ValueError`` if none.
    """
    crit = free_edge_critical_angle(nu)

    def num(t: float) -> float:
        q, cross, _, _, _ = _terms(t, nu)
        return float((q**2 - cross).real)

    grid = np.linspace(1e-6, crit - 1e-9, 2001)
    vals = np.array([num(t) for t in grid])
    change = np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0]
    if change.size == 0:
        raise ValueError(f"no SH0 -> SH0 reflection zero below the critical angle for nu={nu}")
    i = int(change[0])
    return float(brentq(num, grid[i], grid[i + 1], xtol=1e-14))


def free_edge_shn(n: int, theta: ArrayLike, nu: float) -> NDArray[np.complex128]:
    """SHn -> SHn reflection coefficient at a free edge as used by the simulator.

    n = 0: :func:`free_edge_sh0`. n >= 1: +1 at every angle (exact at normal incidence;
    the conversion of SHn to Lamb modes at oblique incidence is not modelled).

    Parameters
    ----------
    n : int
        Mode order.
    theta : array_like
        Incidence angle from the edge normal, rad.
    nu : float
        Poisson's ratio.

    Returns
    -------
    ndarray of complex128, same shape as ``theta``.
    """
    if int(n) != n or n < 0:
        raise ValueError(f"mode order must be a non-negative integer, got {n!r}")
    if n == 0:
        return free_edge_sh0(theta, nu)
    return np.ones(np.shape(theta), dtype=np.complex128)
