"""The full-wave grid: node layout, time step, vacuum cells and absorbing layers.

Nodes sit at half-integer multiples of the spacing h, so plate edges on multiples of h
fall half-way between nodes (see :mod:`fullwave.solver` for the scheme). The spacing
must give at least ``MIN_POINTS_PER_WAVELENGTH`` points per shortest shear wavelength of
the burst's band; the time step is the stricter of the Courant limit and the leapfrog's
own dispersion bound ``TIME_DISPERSION``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

import scenarios
from gwsim.errors import SimulationInputError
from gwsim.excitation import burst_band
from gwsim.reflection import s0_velocity
from scenarios import Scenario

__all__ = [
    "ABSORBING_CELLS_PER_WAVELENGTH",
    "ABSORBING_STRENGTH",
    "COURANT_FRACTION",
    "GRID_BAND_DB",
    "MIN_POINTS_PER_WAVELENGTH",
    "TIME_DISPERSION",
    "FullWaveGrid",
    "Materials",
    "build_grid",
    "material_arrays",
    "points_per_wavelength",
]

#: Spectral level of the burst used to define its band for grid sampling, dB.
GRID_BAND_DB = -40.0
#: Minimum points per shortest shear wavelength in the band (issue 7).
MIN_POINTS_PER_WAVELENGTH = 10.0
#: Courant number used, as a fraction of the stability limit of the scheme.
COURANT_FRACTION = 0.9
#: Largest relative group-velocity error of the 2nd-order leapfrog in time at the burst's
#: centre frequency, ``(omega_0 dt)^2 / 8``. The leapfrog makes waves *fast*: its numerical
#: dispersion ``sin(omega dt / 2) / (dt / 2) = c k`` gives ``c_g = c / cos(omega dt / 2)``.
#: At the stability-limited dt = 0.1 us (h = 1 mm) this is 8e-4 at 128 kHz, an arrival
#: 0.3 us early after 350 us (measured: docs/validation.md), independent of h; 1e-4 keeps it
#: below 0.05 us over 500 us (3 substeps of 0.033 us at 10 MHz sampling).
TIME_DISPERSION = 1.0e-4
#: Density floor in vacuum cells is not needed: buoyancy is set to 0 there.
ABSORBING_CELLS_PER_WAVELENGTH = 2.5
#: Cerjan damping per time step at the outer edge of an absorbing layer.
ABSORBING_STRENGTH = 0.06


def _stability_limit(space_order: int) -> float:
    """Courant limit ``c dt / h`` of the 2D staggered scheme of that order."""
    # sum of |coefficients| of the staggered first derivative, times sqrt(2) in 2D
    coeffs = {2: [1.0], 4: [9 / 8, 1 / 24], 6: [75 / 64, 25 / 384, 3 / 640]}
    if space_order not in coeffs:
        raise SimulationInputError(f"space_order must be 2, 4 or 6, got {space_order}")
    return 1.0 / (np.sqrt(2.0) * sum(coeffs[space_order]))


def points_per_wavelength(scenario: Scenario, spacing: float) -> float:
    """Grid points per shortest shear wavelength in the burst's band (-40 dB), >= 10 wanted."""
    exc = scenario.excitation
    _, f_hi = burst_band(exc.frequency, exc.cycles, exc.window, GRID_BAND_DB)
    return float(scenario.material.shear_velocity / f_hi / spacing)


@dataclass(frozen=True)
class FullWaveGrid:
    """Grid of one full-wave run.

    Attributes
    ----------
    spacing : float
        Node spacing h, m.
    origin : (x, y)
        World position of node (0, 0), m; nodes at ``origin + (i, j) h``.
    shape : (nx, ny)
        Nodes along x and y (devito order: x first).
    dt : float
        Time step, s (the sample interval divided by ``substeps``).
    substeps : int
        Time steps per output sample.
    absorbing : (x_lo, x_hi, y_lo, y_hi) of int
        Absorbing layer thickness in cells on each side (0 = none).
    """

    spacing: float
    origin: tuple[float, float]
    shape: tuple[int, int]
    dt: float
    substeps: int
    absorbing: tuple[int, int, int, int]

    def coords(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Node coordinates along x and y, m."""
        h = self.spacing
        xs = self.origin[0] + h * np.arange(self.shape[0], dtype=np.float64)
        ys = self.origin[1] + h * np.arange(self.shape[1], dtype=np.float64)
        return np.asarray(xs, dtype=np.float64), np.asarray(ys, dtype=np.float64)


def build_grid(
    scenario: Scenario,
    *,
    spacing: float,
    crop: tuple[float, float, float, float] | None = None,
    space_order: int = 4,
) -> FullWaveGrid:
    """Grid covering the plate (or the plate inside ``crop = (x0, x1, y0, y1)``, m).

    Nodes sit at ``(i + 1/2) h`` in world coordinates, so plate edges on multiples of h lie
    half-way between nodes. Sides of ``crop`` that cut through the plate get absorbing
    layers outside the box; plate edges get two vacuum cells (plus the stencil's reach).
    """
    ppw = points_per_wavelength(scenario, spacing)
    if ppw < MIN_POINTS_PER_WAVELENGTH:
        raise SimulationInputError(
            f"fullwave spacing {spacing * 1e3:.2f} mm gives {ppw:.1f} points per shortest "
            f"shear wavelength; at least {MIN_POINTS_PER_WAVELENGTH:.0f} are needed"
        )
    poly = scenarios.plate_polygon(scenario.plate)
    px0, py0, px1, py1 = poly.bounds
    box = (px0, px1, py0, py1) if crop is None else crop
    x0, x1 = max(px0, box[0]), min(px1, box[1])
    y0, y1 = max(py0, box[2]), min(py1, box[3])
    if not (x1 > x0 and y1 > y0):
        raise SimulationInputError(f"fullwave crop {crop} does not overlap the plate")
    h = spacing
    exc = scenario.excitation
    lam_s = scenario.material.shear_velocity / exc.frequency
    n_abs = int(np.ceil(ABSORBING_CELLS_PER_WAVELENGTH * lam_s / h))
    tol = 1e-9
    # a crop side is open (absorbing) where the plate continues beyond it
    open_sides = (
        x0 > px0 + tol,
        x1 < px1 - tol,
        y0 > py0 + tol,
        y1 < py1 - tol,
    )
    pad_free = space_order // 2 + 2
    pads = tuple(n_abs if o else pad_free for o in open_sides)
    ix0 = int(np.floor(x0 / h - 0.5 + tol)) - pads[0]
    ix1 = int(np.ceil(x1 / h - 0.5 - tol)) + pads[1]
    iy0 = int(np.floor(y0 / h - 0.5 + tol)) - pads[2]
    iy1 = int(np.ceil(y1 / h - 0.5 - tol)) + pads[3]
    origin = ((ix0 + 0.5) * h, (iy0 + 0.5) * h)
    shape = (ix1 - ix0 + 1, iy1 - iy0 + 1)
    fs = scenario.acquisition.sample_rate
    c_max = s0_velocity(scenario.material.shear_velocity, scenario.material.poisson_ratio)
    dt_max = COURANT_FRACTION * _stability_limit(space_order) * h / c_max
    # and the leapfrog's own (h-independent) dispersion: (omega_0 dt)^2 / 8 <= TIME_DISPERSION
    dt_max = min(dt_max, np.sqrt(8.0 * TIME_DISPERSION) / (2.0 * np.pi * exc.frequency))
    substeps = max(1, int(np.ceil(1.0 / (fs * dt_max) - 1e-9)))
    absorbing = tuple(p if o else 0 for p, o in zip(pads, open_sides, strict=True))
    return FullWaveGrid(
        spacing=h,
        origin=origin,
        shape=shape,
        dt=1.0 / (fs * substeps),
        substeps=substeps,
        absorbing=absorbing,  # type: ignore[arg-type]
    )


@dataclass(frozen=True)
class Materials:
    """Material arrays on the staggered grid, shape ``grid.shape`` (x, y) each.

    Attributes
    ----------
    solid : bool
        Node inside the plate (and inside the crop box with its layers).
    lam, mu : float
        Lame parameters at the nodes (normal stresses), Pa; 0 in vacuum.
    mu_xy : float
        Shear modulus at ``(i + 1/2, j + 1/2)`` (shear stress): harmonic mean of the four
        neighbouring nodes, 0 if any of them is vacuum.
    bx, by : float
        Buoyancy 1/rho at ``(i + 1/2, j)`` and ``(i, j + 1/2)`` (velocities): inverse of
        the arithmetic mean density of the two neighbouring nodes, 0 if both are vacuum.
    damp : float
        Per-step multiplier of the absorbing layers (1 outside them).
    """

    solid: NDArray[np.bool_]
    lam: NDArray[np.float64]
    mu: NDArray[np.float64]
    mu_xy: NDArray[np.float64]
    bx: NDArray[np.float64]
    by: NDArray[np.float64]
    damp: NDArray[np.float64]


def _shift(a: NDArray[np.float64], axis: int) -> NDArray[np.float64]:
    """``a`` at index + 1 along ``axis`` (edge-replicated)."""
    out = np.roll(a, -1, axis=axis)
    idx = [slice(None)] * a.ndim
    idx[axis] = slice(-1, None)
    out[tuple(idx)] = a[tuple(idx)]
    return out


def material_arrays(scenario: Scenario, grid: FullWaveGrid) -> Materials:
    """Lame parameters, harmonic shear modulus, buoyancy and damping on ``grid``."""
    import shapely

    m = scenario.material
    rho = m.density
    mu0 = rho * m.shear_velocity**2
    c_p = s0_velocity(m.shear_velocity, m.poisson_ratio)
    lam0 = rho * c_p**2 - 2.0 * mu0
    xs, ys = grid.coords()
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    poly = scenarios.plate_polygon(scenario.plate)
    solid = np.asarray(shapely.contains_xy(poly, X, Y), dtype=bool)
    mu = np.where(solid, mu0, 0.0)
    lam = np.where(solid, lam0, 0.0)
    # harmonic mean of the four nodes around (i+1/2, j+1/2); zero if any node is vacuum
    s00 = solid
    s10 = _shift(solid.astype(float), 0) > 0.5
    s01 = _shift(solid.astype(float), 1) > 0.5
    s11 = _shift(_shift(solid.astype(float), 0), 1) > 0.5
    all4 = s00 & s10 & s01 & s11
    mu_xy = np.where(all4, mu0, 0.0)  # harmonic mean of equal values, 0 with any vacuum
    dens = np.where(solid, rho, 0.0)
    rx = 0.5 * (dens + _shift(dens, 0))
    ry = 0.5 * (dens + _shift(dens, 1))
    with np.errstate(divide="ignore"):
        bx = np.where(rx > 0, 1.0 / np.where(rx > 0, rx, 1.0), 0.0)
        by = np.where(ry > 0, 1.0 / np.where(ry > 0, ry, 1.0), 0.0)
    damp = np.ones(grid.shape)
    nx, ny = grid.shape
    for axis, (lo, hi) in enumerate(
        ((grid.absorbing[0], grid.absorbing[1]), (grid.absorbing[2], grid.absorbing[3]))
    ):
        n = grid.shape[axis]
        i = np.arange(n, dtype=float)
        d = np.zeros(n)
        if lo:
            d = np.maximum(d, (lo - i) / lo)
        if hi:
            d = np.maximum(d, (i - (n - 1 - hi)) / hi)
        prof = np.exp(-ABSORBING_STRENGTH * np.clip(d, 0, 1) ** 2)
        damp *= prof[:, None] if axis == 0 else prof[None, :]
    del nx, ny
    return Materials(solid, lam, mu, mu_xy, bx, by, damp)
