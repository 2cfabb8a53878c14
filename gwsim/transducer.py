"""Periodic-permanent-magnet (PPM) EMAT as a wavenumber filter (docs/physics.md, section 2).

Model: 2P transverse line forces of alternating sign at pitch ``lambda_P / 2`` along the
transducer's +x (wave) axis, centred on the transducer, each of length ``W`` (the
aperture) across it. Positions ``x_m = (m - (2P - 1)/2) lambda_P / 2``, m = 0 .. 2P-1.
This is the standard model of a PPM EMAT (R. B. Thompson, "Physical principles of
measurements with EMAT transducers", Physical Acoustics XIX, 1990; P. A. Petcher,
S. E. Burrows, S. Dixon, "Shear horizontal (SH) ultrasound wave propagation around
smooth corners", Ultrasonics 54, 2014, for the PPM array factor).

Phase convention: time dependence ``exp(i omega t)`` and a wave ``exp(-i k x)``; the
array factor is ``AF(k) = (1/2P) sum_m (-1)^m exp(-i k x_m)``. With the symmetric
positions it is purely imaginary, odd in k, and ``AF(2 pi / lambda_P) = -i (-1)^P``.
In closed form, with ``delta = k - 2 pi / lambda_P``,

    |AF(k)| = |sin(P delta lambda_P / 2) / (2P sin(delta lambda_P / 4))|,

so the main lobe has its first nulls at ``delta = +-2 pi / (P lambda_P)``.

Directivity (one way, SH from a transverse force) at angle phi of the ray from +x:

    D(phi, k) = cos(phi) * sinc(k W sin(phi) / 2) * AF(k cos(phi))

(``sinc(x) = sin(x)/x`` here). ``D(phi + pi) = D(phi)`` exactly (bidirectional: cos and AF
both change sign). Reception is reciprocal: apply the same D at the arrival angle.

Near field (issue 7). The receivers sit 4-5 cm beside the generator and echoes come from
0.2-1 m, inside the Fresnel distance ``(2P lambda_P/2)^2 / lambda_P`` ~ 0.9 m of the
15 cm array, so the synthesis does not use the far-field product ``D_tx D_rx
exp(-i k L)/sqrt(L)`` but the sum over the (2P)^2 pairs of line forces with exact
distances (:func:`pair_terms`, :func:`leg_pair_terms`, evaluated by
:func:`pair_transfer`); it tends to the far-field product as L grows. The direct
generator -> receiver coupling of the two overlapping footprints is the exact 2D sum of
the line-source Green's function ``H0^(2)(k r)`` over both footprints
(:func:`direct_coupling`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

__all__ = [
    "PairTerms",
    "force_positions",
    "array_factor",
    "directivity",
    "direct_coupling",
    "leg_pair_terms",
    "pair_terms",
    "pair_transfer",
    "pulse_echo_beta",
    "beam_pattern_db",
]


def _check(wavelength: float, periods: int) -> None:
    if not wavelength > 0.0:
        raise ValueError(f"wavelength must be > 0 m, got {wavelength!r}")
    if int(periods) != periods or periods < 1:
        raise ValueError(f"periods must be a positive integer, got {periods!r}")


def force_positions(wavelength: float, periods: int) -> NDArray[np.float64]:
    """Positions of the 2P line forces along the wave axis.

    Parameters
    ----------
    wavelength : float
        Magnet period lambda_P, m.
    periods : int
        Number of periods P.

    Returns
    -------
    ndarray, shape (2P,)
        ``x_m = (m - (2P - 1)/2) lambda_P / 2``, m; force m has sign ``(-1)^m``.
    """
    _check(wavelength, periods)
    m = np.arange(2 * int(periods), dtype=np.float64)
    return (m - (2 * periods - 1) / 2.0) * wavelength / 2.0


def array_factor(k: ArrayLike, wavelength: float, periods: int) -> NDArray[np.complex128]:
    """Array factor of the 2P alternating line forces, normalised by 2P.

    ``AF(k) = (1/2P) sum_m (-1)^m exp(-i k x_m)``, evaluated in closed form by the
    geometric series (exact, also at its peaks); ``AF(2 pi/lambda_P) = -i (-1)^P``.

    Parameters
    ----------
    k : array_like
        Wavenumber along the transducer axis, rad/m, any shape (may be negative).
    wavelength : float
        Magnet period lambda_P, m.
    periods : int
        Number of periods P.

    Returns
    -------
    ndarray of complex128, same shape as ``k``.
    """
    _check(wavelength, periods)
    kk = np.asarray(k, dtype=np.float64)
    p = int(periods)
    n = 2 * p
    # (-1)^m exp(-i k x_m) = exp(-i k x_0) q^m with q = -exp(-i k lambda/2), x_0 = -(n-1) lambda/4
    # sum = exp(-i k x_0) (1 - q^n)/(1 - q); written with half-angles to stay exact at q -> 1.
    a = (kk * wavelength / 2.0 + np.pi) / 2.0  # q = exp(-2 i a)
    # sum_m q^m = exp(-i a (n-1)) sin(n a)/sin(a); exp(-i k x_0) exp(-i a (n-1)) = exp(i c)
    c = kk * (n - 1) * wavelength / 4.0 - a * (n - 1)
    sin_a = np.sin(a)
    near = np.abs(sin_a) < 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(near, 0.0, np.sin(n * a) / np.where(near, 1.0, sin_a))
    # limit sin(n a)/sin(a) at a = j pi is n cos(n j pi)/cos(j pi) = n (-1)^{j(n-1)}
    j = np.round(a / np.pi)
    lim = n * np.cos(n * j * np.pi) / np.cos(j * np.pi)
    ratio = np.where(near, lim, ratio)
    return np.asarray(np.exp(1j * c) * ratio / n, dtype=np.complex128)


def directivity(
    phi: ArrayLike,
    k: ArrayLike,
    *,
    wavelength: float,
    periods: int,
    aperture: float,
) -> NDArray[np.complex128]:
    """One-way directivity of the PPM EMAT for SH waves.

    ``D = cos(phi) * sinc(k W sin(phi) / 2) * AF(k cos(phi))`` with ``sinc(x) = sin x / x``.

    Parameters
    ----------
    phi : array_like
        Angle of the ray direction from the transducer's +x axis, rad (any value).
    k : array_like
        Wavenumber of the mode, rad/m; broadcast against ``phi``.
    wavelength : float
        Magnet period lambda_P, m.
    periods : int
        Number of periods P.
    aperture : float
        Active width W across the wave axis, m.

    Returns
    -------
    ndarray of complex128, shape ``broadcast(phi, k)``.
        Dimensionless; ``|D(0, 2 pi/lambda_P)| = 1``; ``D(phi + pi) = D(phi)``.
    """
    ph = np.asarray(phi, dtype=np.float64)
    kk = np.asarray(k, dtype=np.float64)
    ph, kk = np.broadcast_arrays(ph, kk)
    c, s = np.cos(ph), np.sin(ph)
    aperture_term = np.sinc(kk * aperture * s / (2.0 * np.pi))
    return np.asarray(
        c * aperture_term * array_factor(kk * c, wavelength, periods), dtype=np.complex128
    )


def beam_pattern_db(
    phi: ArrayLike,
    *,
    wavelength: float,
    periods: int,
    aperture: float,
    k: float,
) -> NDArray[np.float64]:
    """Pulse-echo beam pattern ``20 log10(|D(phi)|^2 / |D(0)|^2)``, dB.

    Parameters
    ----------
    phi : array_like
        Angles from the axis, rad.
    wavelength, periods, aperture : see :func:`directivity`.
    k : float
        Wavenumber, rad/m.

    Returns
    -------
    ndarray of float64, same shape as ``phi`` (``-inf`` at nulls).
    """
    d = np.abs(directivity(phi, k, wavelength=wavelength, periods=periods, aperture=aperture))
    d0 = np.abs(directivity(0.0, k, wavelength=wavelength, periods=periods, aperture=aperture))
    with np.errstate(divide="ignore"):
        return np.asarray(40.0 * np.log10(d / d0), dtype=np.float64)


def pulse_echo_beta(*, wavelength: float, periods: int, aperture: float, k: float) -> float:
    """-3 dB half-angle beta of the pulse-echo beam ``|D(phi)|^2``.

    beta solves ``20 log10(|D(beta)|^2 / |D(0)|^2) = -3`` on the main lobe; found by
    scanning phi in [0, pi/2] for the first crossing and refining with Brent's method.

    Parameters
    ----------
    wavelength : float
        Magnet period lambda_P, m.
    periods : int
        Number of periods P.
    aperture : float
        Aperture W, m.
    k : float
        Wavenumber at which the beam is evaluated, rad/m (e.g. ``2 pi / lambda_P``).

    Returns
    -------
    float
        beta, rad.

    Raises
    ------
    ValueError
        If the pattern does not fall to -3 dB within 90 degrees.
    """

    def level(p: float) -> float:
        return float(
            beam_pattern_db(p, wavelength=wavelength, periods=periods, aperture=aperture, k=k)
        )

    grid = np.linspace(0.0, np.pi / 2.0, 2001)
    vals = beam_pattern_db(grid, wavelength=wavelength, periods=periods, aperture=aperture, k=k)
    below = np.nonzero(vals <= -3.0)[0]
    if below.size == 0:
        raise ValueError("beam pattern does not fall to -3 dB within 90 degrees")
    i = int(below[0])
    return float(brentq(lambda p: level(p) + 3.0, grid[i - 1], grid[i], xtol=1e-12))


# ---- near field -------------------------------------------------------------------------
@dataclass(frozen=True)
class PairTerms:
    """Wavenumber-independent terms of the line-force pairs of paths, shape (paths, pairs).

    The transfer of path p (:func:`pair_transfer`) is

        H_p(k) = sum_q amp[p, q] sinc(k W sin_tx[p, q] / 2) sinc(k W sin_rx[p, q] / 2)
                 exp(-i k dist[p, q] - k^2 fresnel[p, q])

    with ``sinc(x) = sin x / x``. Pairs with ``amp == 0`` are padding.

    Attributes
    ----------
    amp : float, m^-1/2
        Sign of both forces x polarisation / sqrt(pair distance) / (2P)^2.
    dist : float, m
        Pair distance plus the mean aperture (Fresnel) path excess ``<u^2> / (2 r)``.
    sin_tx, sin_rx : float
        Sine of the angle between the pair's direction and each transducer's wave axis.
    fresnel : float, m^2
        ``kappa_2 / (8 r^2)``: the aperture's Fresnel-phase spread as a Gaussian in k.
    """

    amp: NDArray[np.float64]
    dist: NDArray[np.float64]
    sin_tx: NDArray[np.float64]
    sin_rx: NDArray[np.float64]
    fresnel: NDArray[np.float64]


def _unit(a: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.stack([np.cos(a), np.sin(a)], axis=-1)


def _pairs(
    d: NDArray[np.float64],
    u_tx: NDArray[np.float64],
    u_rx: NDArray[np.float64],
    sign: NDArray[np.float64],
    aperture: float,
) -> tuple[NDArray[np.float64], ...]:
    """Distance, axis cosines and sines of pair vectors ``d`` (..., 2)."""
    r = np.hypot(d[..., 0], d[..., 1])
    dh = d / r[..., None]
    c_tx = np.einsum("...i,...i->...", dh, u_tx)
    c_rx = np.einsum("...i,...i->...", dh, u_rx)
    s_tx = dh[..., 0] * u_tx[..., 1] - dh[..., 1] * u_tx[..., 0]
    s_rx = dh[..., 0] * u_rx[..., 1] - dh[..., 1] * u_rx[..., 0]
    w2 = aperture**2
    ct2, cr2 = c_tx**2, c_rx**2
    # u = y_rx c_rx - y_tx c_tx, y uniform on [-W/2, W/2]: cumulants of u^2
    k1 = w2 * (ct2 + cr2) / 12.0
    k2 = w2 * w2 * ((ct2 * ct2 + cr2 * cr2) / 180.0 + ct2 * cr2 / 36.0)
    amp = sign * c_tx * c_rx / np.sqrt(r)
    return amp, r + k1 / (2.0 * r), s_tx, s_rx, k2 / (8.0 * r * r)


def pair_terms(
    length: ArrayLike,
    alpha_tx: ArrayLike,
    alpha_rx: ArrayLike,
    reflections: ArrayLike,
    *,
    wavelength: float,
    periods: int,
    aperture: float,
) -> PairTerms:
    """Line-force pairs of unfolded (image-source) paths, generator -> receiver.

    Ray frame: the generator's image at the origin, the ray along +x, the receiver at
    ``(L, 0)``. The image's axis is at ``-alpha_tx`` from the ray for an even number of
    reflections (an even number of mirrors is a rotation) and at ``+alpha_tx`` for an odd
    one; the receiver's axis at ``pi - alpha_rx``. Force m sits at ``x_m`` along its
    axis (:func:`force_positions`). Each pair gets its exact distance r, the
    polarisation of a transverse force read by a transverse receiver,
    ``(d.u_tx)(d.u_rx)`` for the pair direction d (the in-plane S-wave displacement
    ``(I - d d) f``, projected on the receiver's transverse axis), with ``(-1)^reflections``
    (the transverse displacement ``u . rot90(d)`` of a ray changes sign at a free edge
    at normal incidence, where the edge coefficient of :mod:`gwsim.reflection` is +1), and
    ``1/sqrt(r)`` (2D spreading; the frequency factor of the line-source Green's function
    is applied per mode by the synthesis). The aperture W of each line enters per pair
    through its far-field sinc at the pair's own angle and a second-order (Fresnel)
    correction of the phase spread across the two apertures.

    For L much larger than the array, ``pair_transfer`` tends to
    ``(-1)^(reflections+1) D(alpha_tx, k) D(alpha_rx, k) exp(-i k L) / sqrt(L)``.

    Parameters
    ----------
    length : array_like, m
        Unfolded path lengths L (> 0), shape (n,).
    alpha_tx : array_like, rad
        Departure direction from the generator's axis.
    alpha_rx : array_like, rad
        Direction the wave comes from at the receiver, from the receiver's axis.
    reflections : array_like of int
        Number of mirror reflections of the path (its order).
    wavelength, periods, aperture : see :func:`directivity`.

    Returns
    -------
    PairTerms with arrays of shape (n, (2P)^2).
    """
    L = np.atleast_1d(np.asarray(length, dtype=np.float64))
    a_t = np.atleast_1d(np.asarray(alpha_tx, dtype=np.float64))
    a_r = np.atleast_1d(np.asarray(alpha_rx, dtype=np.float64))
    n_refl = np.atleast_1d(np.asarray(reflections))
    xm = force_positions(wavelength, periods)
    sm = np.where(np.arange(xm.size) % 2 == 0, 1.0, -1.0)
    mirror = np.where(n_refl % 2 == 1, 1.0, -1.0)
    u_tx = np.stack([np.cos(a_t), mirror * np.sin(a_t)], axis=-1)  # (n, 2)
    u_rx = np.stack([-np.cos(a_r), np.sin(a_r)], axis=-1)
    src = xm[None, :, None] * u_tx[:, None, :]  # (n, m, 2)
    rec = (
        np.stack([L, np.zeros_like(L)], axis=-1)[:, None, :] + xm[None, :, None] * u_rx[:, None, :]
    )
    d = rec[:, None, :, :] - src[:, :, None, :]  # (n, m_tx, m_rx, 2)
    sign = (
        np.where(n_refl % 2 == 1, -1.0, 1.0)[:, None, None] * sm[None, :, None] * sm[None, None, :]
    )
    ut = np.broadcast_to(u_tx[:, None, None, :], d.shape)
    ur = np.broadcast_to(u_rx[:, None, None, :], d.shape)
    amp, dist, s_t, s_r, q = _pairs(d, ut, ur, sign, aperture)
    n = L.size
    norm = 1.0 / xm.size**2
    return PairTerms(
        (amp * norm).reshape(n, -1),
        dist.reshape(n, -1),
        s_t.reshape(n, -1),
        s_r.reshape(n, -1),
        q.reshape(n, -1),
    )


def leg_pair_terms(
    r_tx: ArrayLike,
    alpha_tx: ArrayLike,
    r_rx: ArrayLike,
    alpha_rx: ArrayLike,
    *,
    wavelength: float,
    periods: int,
    aperture: float,
) -> PairTerms:
    """Line-force pairs of paths through a point (a diffracting vertex), no mirrors.

    Generator -> vertex over ``r_tx`` leaving at ``alpha_tx`` from the generator's axis,
    vertex -> receiver over ``r_rx`` arriving from ``alpha_rx`` (receiver's axis). Each
    force has its own distance to the vertex; a pair's terms are the products (amplitudes,
    ``1/sqrt(r_m r_n)``) and sums (distances, Fresnel terms) of its two legs, with the
    sign of a path with one reflection: the Neumann UTD coefficient
    (:mod:`gwsim.diffraction`) is continuous with the reflected field of the scalar model
    (``R = +1``) at the reflection boundaries, so the diffracted path carries the sign of
    the reflected ones (the full wave agrees: docs/validation.md, cases c and d; near a
    shadow boundary, i.e. forward past the vertex, the scalar model's sign is then the
    opposite of the direct field's, a limit of the scalar model of in-plane shear). Tends
    to ``D(alpha_tx) D(alpha_rx) exp(-i k (r_tx + r_rx)) / sqrt(r_tx r_rx)``.
    """
    rt = np.atleast_1d(np.asarray(r_tx, dtype=np.float64))
    rr = np.atleast_1d(np.asarray(r_rx, dtype=np.float64))
    a_t = np.atleast_1d(np.asarray(alpha_tx, dtype=np.float64))
    a_r = np.atleast_1d(np.asarray(alpha_rx, dtype=np.float64))
    xm = force_positions(wavelength, periods)
    sm = np.where(np.arange(xm.size) % 2 == 0, 1.0, -1.0)
    u_tx = np.stack([np.cos(a_t), -np.sin(a_t)], axis=-1)
    u_rx = np.stack([-np.cos(a_r), np.sin(a_r)], axis=-1)
    zero = np.zeros_like(rt)
    d_tx = np.stack([rt, zero], axis=-1)[:, None, :] - xm[None, :, None] * u_tx[:, None, :]
    d_rx = np.stack([rr, zero], axis=-1)[:, None, :] + xm[None, :, None] * u_rx[:, None, :]
    out = []
    for d, u in ((d_tx, u_tx), (d_rx, u_rx)):
        r = np.hypot(d[..., 0], d[..., 1])
        dh = d / r[..., None]
        c = np.einsum("nmi,ni->nm", dh, u)
        s_ = dh[..., 0] * u[:, None, 1] - dh[..., 1] * u[:, None, 0]
        k1 = aperture**2 * c**2 / 12.0
        k2 = aperture**4 * c**4 / 180.0
        out.append((c / np.sqrt(r), r + k1 / (2.0 * r), s_, k2 / (8.0 * r * r)))
    (a1, d1, s1, q1), (a2, d2, s2, q2) = out
    n = rt.size
    sign = -sm[:, None] * sm[None, :] / xm.size**2  # as one reflection, see above
    return PairTerms(
        (a1[:, :, None] * a2[:, None, :] * sign).reshape(n, -1),
        (d1[:, :, None] + d2[:, None, :]).reshape(n, -1),
        np.broadcast_to(s1[:, :, None], (n, xm.size, xm.size)).reshape(n, -1),
        np.broadcast_to(s2[:, None, :], (n, xm.size, xm.size)).reshape(n, -1),
        (q1[:, :, None] + q2[:, None, :]).reshape(n, -1),
    )


def pair_transfer(terms: PairTerms, k: ArrayLike, aperture: float) -> NDArray[np.complex128]:
    """``H_p(k)`` of :class:`PairTerms` (NumPy reference), shape (paths, len(k)).

    Parameters
    ----------
    terms : PairTerms
    k : array_like, rad/m
        Wavenumbers, shape (nb,).
    aperture : float, m
    """
    kk = np.asarray(k, dtype=np.float64)[None, None, :]
    s = aperture / (2.0 * np.pi)
    h = (
        terms.amp[..., None]
        * np.sinc(kk * s * terms.sin_tx[..., None])
        * np.sinc(kk * s * terms.sin_rx[..., None])
        * np.exp(-1j * kk * terms.dist[..., None] - kk * kk * terms.fresnel[..., None])
    )
    return np.asarray(h.sum(axis=1), dtype=np.complex128)


#: Aperture points per line force in :func:`direct_coupling` (1 mm for W = 30 mm).
DIRECT_APERTURE_POINTS = 30


def direct_coupling(
    k: ArrayLike,
    offset: tuple[float, float],
    *,
    wavelength: float,
    periods: int,
    aperture: float,
    points: int = DIRECT_APERTURE_POINTS,
) -> NDArray[np.complex128]:
    """Exact 2D coupling of a generator and a receiver sharing one wave axis.

    Sum over both footprints (2P line forces each, ``points`` midpoints across each
    line's aperture) of the transverse-force -> transverse-receiver S-wave coupling
    ``(d.u)^2`` times the 2D line-source Green's function, scaled so that its far field is
    ``exp(-i k r) / sqrt(r)`` like every other path:

        g(k, r) = sqrt(pi k / 2) exp(-i pi / 4) H0^(2)(k r)   (-> exp(-i k r)/sqrt(r)),

    the outside closed form of the SH (in-plane shear) Green's function in 2D (e.g.
    Morse & Feshbach 1953, sec. 7.2; Kausel, *Fundamental Solutions in Elastodynamics*,
    2006, eq. for the plane-strain line load, shear part). Checked against the devito
    full-wave model: docs/validation.md. Distances shorter than half the aperture
    sampling are clipped to it (only reached if the footprints touch).

    Parameters
    ----------
    k : array_like, rad/m, shape (nb,)
    offset : (x, y), m
        Receiver centre relative to the generator centre in the sensor frame (x along
        the common wave axis).
    wavelength, periods, aperture : see :func:`directivity`.
    points : int
        Midpoints per line across the aperture.

    Returns
    -------
    ndarray (nb,) complex128, normalised like :func:`pair_transfer` (``1/(2P)^2``).
    """
    from scipy.special import hankel2

    _check(wavelength, periods)
    kk = np.asarray(k, dtype=np.float64)
    n = 2 * int(periods)
    # x_n - x_m = i lambda/2 for i = -(n-1)..n-1, with (-1)^(m+n) = (-1)^i, (n - |i|) pairs
    i = np.arange(-(n - 1), n)
    dx = offset[0] + i * wavelength / 2.0
    w_x = np.where(i % 2 == 0, 1.0, -1.0) * (n - np.abs(i)) / n**2
    # y_b - y_a = j W / points, (points - |j|) pairs of the points^2
    j = np.arange(-(points - 1), points)
    dy = offset[1] + j * aperture / points
    w_y = (points - np.abs(j)) / points**2
    X, Y = np.meshgrid(dx, dy, indexing="ij")
    r = np.maximum(np.hypot(X, Y), 0.5 * aperture / points)
    w = (w_x[:, None] * w_y[None, :]) * (X / r) ** 2
    keep = w != 0.0
    r, w = r[keep], w[keep]
    out = np.empty(kk.shape, dtype=np.complex128)
    for b, kb in enumerate(kk):
        if kb <= 0.0:
            out[b] = 0.0
            continue
        g = np.sqrt(np.pi * kb / 2.0) * np.exp(-0.25j * np.pi) * hankel2(0, kb * r)
        out[b] = np.sum(w * g)
    return out
