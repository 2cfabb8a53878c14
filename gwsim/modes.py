"""Shear-horizontal (SH) plate modes in closed form (docs/physics.md, section 1).

A traction-free isotropic plate of thickness ``d`` (m) and bulk shear velocity ``c_T`` (m/s)
carries the SH modes SHn, n = 0, 1, 2, ..., with through-thickness displacement
``u_n(z) = cos(n pi z / d)`` (0 <= z <= d) and the dispersion relation

    k_n(omega)^2 = (omega / c_T)^2 - (n pi / d)^2,

so that the cut-off is ``f_c = n c_T / (2 d)``, the phase velocity
``c_p = c_T / sqrt(1 - (f_c/f)^2)`` and the group velocity ``c_g = c_T sqrt(1 - (f_c/f)^2)``
(``c_p c_g = c_T^2``). SH0 is non-dispersive (``c_p = c_g = c_T``).
Source: J. L. Rose, *Ultrasonic Guided Waves in Solid Media*, Cambridge UP 2014, ch. 9;
B. A. Auld, *Acoustic Fields and Waves in Solids*, vol. 2, 2nd ed. 1990, ch. 10.

Time convention of the whole simulator: fields vary as ``exp(i (omega t - k x))``, so a
positive wavenumber delays a positive frequency (synthesis multiplies by ``exp(-i k L)``).

All functions accept NumPy arrays (any shape) for the frequency argument and return an
array of the same shape.
"""

from __future__ import annotations

import re

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "mode_order",
    "cutoff_frequency",
    "wavenumber",
    "propagating",
    "phase_velocity",
    "group_velocity",
    "phase_matched_frequency",
    "transduction_factor",
]

_MODE_RE = re.compile(r"^SH(0|[1-9][0-9]*)$")


def mode_order(name: str) -> int:
    """Order n of a mode name.

    Parameters
    ----------
    name : str
        ``"SH0"``, ``"SH1"``, ... (exactly this spelling).

    Returns
    -------
    int
        The order n >= 0.

    Raises
    ------
    ValueError
        If ``name`` is not of the form ``SH<n>``.

    Examples
    --------
    >>> mode_order("SH12")
    12
    """
    match = _MODE_RE.match(name) if isinstance(name, str) else None
    if match is None:
        raise ValueError(f"unknown mode {name!r}: expected 'SH<n>' such as 'SH0' or 'SH1'")
    return int(match.group(1))


def _check_order(n: int) -> int:
    if int(n) != n or n < 0:
        raise ValueError(f"mode order must be a non-negative integer, got {n!r}")
    return int(n)


def cutoff_frequency(n: int, thickness: float, c_t: float) -> float:
    """Cut-off frequency of SHn, ``f_c = n c_T / (2 d)``.

    Parameters
    ----------
    n : int
        Mode order.
    thickness : float
        Plate thickness d, m.
    c_t : float
        Bulk shear velocity, m/s.

    Returns
    -------
    float
        Hz (0 for SH0).

    Examples
    --------
    >>> cutoff_frequency(1, 0.010, 3200.0)
    160000.0
    """
    n = _check_order(n)
    return n * c_t / (2.0 * thickness)


def _kz2(n: int, omega: NDArray[np.float64], thickness: float, c_t: float) -> NDArray[np.float64]:
    """(omega/c_T)^2 - (n pi/d)^2, rad^2/m^2."""
    return (omega / c_t) ** 2 - (n * np.pi / thickness) ** 2


def wavenumber(n: int, omega: ArrayLike, thickness: float, c_t: float) -> NDArray[np.float64]:
    """Real wavenumber of SHn, ``k_n = sign(omega) sqrt((omega/c_T)^2 - (n pi/d)^2)``.

    Below cut-off the mode is evanescent; this function returns 0.0 there (the simulator
    only propagates real modes; use :func:`propagating` to mask). The sign follows
    ``omega`` so that ``k(-omega) = -k(omega)`` (Hermitian symmetry of real signals).

    Parameters
    ----------
    n : int
        Mode order.
    omega : array_like
        Angular frequency, rad/s, any shape.
    thickness : float
        Plate thickness d, m.
    c_t : float
        Bulk shear velocity, m/s.

    Returns
    -------
    ndarray of float64
        Wavenumber, rad/m, same shape as ``omega``.
    """
    n = _check_order(n)
    w = np.asarray(omega, dtype=np.float64)
    kz2 = _kz2(n, w, thickness, c_t)
    return np.sign(w) * np.sqrt(np.maximum(kz2, 0.0))


def propagating(n: int, omega: ArrayLike, thickness: float, c_t: float) -> NDArray[np.bool_]:
    """True where SHn propagates: strictly above cut-off (and ``omega != 0`` for SH0).

    Parameters
    ----------
    n : int
        Mode order.
    omega : array_like
        Angular frequency, rad/s.
    thickness, c_t : float
        Plate thickness (m) and shear velocity (m/s).

    Returns
    -------
    ndarray of bool, same shape as ``omega``.
    """
    n = _check_order(n)
    w = np.asarray(omega, dtype=np.float64)
    return np.asarray(_kz2(n, w, thickness, c_t) > 0.0)


def _cut_ratio2(n: int, f: ArrayLike, thickness: float, c_t: float) -> NDArray[np.float64]:
    """1 - (f_c / f)^2 with NaN where it is not positive."""
    fa = np.abs(np.asarray(f, dtype=np.float64))
    fc = cutoff_frequency(n, thickness, c_t)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = 1.0 - (fc / fa) ** 2
    r = np.where((fa > fc) & (fa > 0.0), r, np.nan)
    return np.asarray(r, dtype=np.float64)


def phase_velocity(n: int, f: ArrayLike, thickness: float, c_t: float) -> NDArray[np.float64]:
    """Phase velocity ``c_p = c_T / sqrt(1 - (f_c/f)^2)``, m/s; NaN at and below cut-off.

    Parameters
    ----------
    n : int
        Mode order.
    f : array_like
        Frequency, Hz.
    thickness, c_t : float
        Plate thickness (m) and shear velocity (m/s).

    Returns
    -------
    ndarray of float64, same shape as ``f``.
    """
    return c_t / np.sqrt(_cut_ratio2(n, f, thickness, c_t))


def group_velocity(n: int, f: ArrayLike, thickness: float, c_t: float) -> NDArray[np.float64]:
    """Group velocity ``c_g = c_T sqrt(1 - (f_c/f)^2)``, m/s; NaN at and below cut-off.

    Parameters
    ----------
    n : int
        Mode order.
    f : array_like
        Frequency, Hz.
    thickness, c_t : float
        Plate thickness (m) and shear velocity (m/s).

    Returns
    -------
    ndarray of float64, same shape as ``f``.

    Examples
    --------
    >>> float(group_velocity(0, 128e3, 0.010, 3200.0))
    3200.0
    """
    return c_t * np.sqrt(_cut_ratio2(n, f, thickness, c_t))


def phase_matched_frequency(n: int, wavelength: float, thickness: float, c_t: float) -> float:
    """Frequency at which SHn has wavelength ``lambda``: ``2 pi / k_n(f) = lambda``.

    ``f = c_T / (2 pi) sqrt((2 pi / lambda)^2 + (n pi / d)^2)``.

    Parameters
    ----------
    n : int
        Mode order.
    wavelength : float
        Wavelength (e.g. the PPM magnet period lambda_P), m.
    thickness, c_t : float
        Plate thickness (m) and shear velocity (m/s).

    Returns
    -------
    float
        Hz.

    Examples
    --------
    >>> round(phase_matched_frequency(0, 0.025, 0.010, 3200.0))
    128000
    >>> round(phase_matched_frequency(1, 0.025, 0.010, 3200.0) / 1e3, 1)
    204.9
    """
    n = _check_order(n)
    k = 2.0 * np.pi / wavelength
    return float(c_t / (2.0 * np.pi) * np.hypot(k, n * np.pi / thickness))


def transduction_factor(
    n: int, omega: ArrayLike, thickness: float, c_t: float
) -> NDArray[np.float64]:
    """Relative pulse-echo transduction (transmit x receive) of SHn by a surface line force.

    By the normal-mode expansion (Auld vol. 2, ch. 10, eq. 10.43 ff.; Rose 2014, ch. 9) a
    surface line force F launches mode n with amplitude ``a_n = F u_n(s) / (4 P_n)``
    where ``P_n = omega mu k_n I_n / 2`` is the power of the unit mode and
    ``I_n = int_0^d u_n(z)^2 dz`` (``d`` for n = 0, ``d/2`` for n > 0); a surface
    receiver senses ``u_n(s) a_n``. With ``u_n(s) = 1`` the product is proportional to
    ``1 / (omega k_n I_n)``. Normalised to SH0 at the same frequency this is

        T_n(omega) = (2 - delta_n0) (omega / c_T) / k_n(omega),

    exactly 1 for SH0 and 0 below cut-off. Near cut-off ``T_n`` grows as
    ``1/sqrt(f - f_c)`` (the well-known cut-off resonance of SH modes); the PPM array
    factor vanishes at k = 0, so the product with :func:`gwsim.transducer.array_factor`
    stays finite.

    Parameters
    ----------
    n : int
        Mode order.
    omega : array_like
        Angular frequency, rad/s.
    thickness, c_t : float
        Plate thickness (m) and shear velocity (m/s).

    Returns
    -------
    ndarray of float64
        Dimensionless, same shape as ``omega``.
    """
    n = _check_order(n)
    w = np.asarray(omega, dtype=np.float64)
    if n == 0:
        return np.ones_like(w)
    k = np.abs(wavenumber(n, w, thickness, c_t))
    prop = propagating(n, w, thickness, c_t)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = 2.0 * (np.abs(w) / c_t) / k
    return np.where(prop, t, 0.0)
