"""Frequency-domain synthesis of A-scans from ray paths (docs/physics.md, section 8).

For each mode n and each frequency bin f inside the burst's band the received spectrum is

    Y(f) = E(f) * sum_paths  N_path(k_n) T_n(f) g_n(f)
                             * prod(R, T, D) * 10^(-a L / 20)

with E the DFT of the sampled tone burst; N the PPM EMAT pair: the sum over the (2P)^2
pairs of line forces of generator and receiver of polarisation x aperture x
``exp(-i k_n r) / sqrt(r)`` with each pair's exact unfolded distance r (near field,
:func:`gwsim.transducer.pair_terms`; it tends to ``-+D_tx D_rx exp(-i k L)/sqrt(L)`` far
away), for the direct path the exact 2D Green's function over both footprints
(:func:`gwsim.transducer.direct_coupling`); T_n the surface-force transduction of the
mode (gwsim.modes); ``g_n = sqrt(k_n / k_ref) exp(i pi / 4)`` the frequency factor of the
2D line-source Green's function ``H0^(2)(k r) ~ sqrt(2 / (pi k r)) exp(-i (k r - pi/4))``
read as particle velocity (what an EMAT measures: ``i omega / k`` x displacement), with
``k_ref = 2 pi f0 / c_T``; R/T the edge and weld coefficients (gwsim.reflection,
gwsim.weld_modes: same-mode R_nn, T_nn of the multimode solution), the calibrated wedge
coefficient for diffracted paths (gwsim.diffraction: UTD continuous with the elastic GO
plus a full-wave correction table, with ``1/sqrt(r_in r_out)`` per force pair), and the
attenuation a in dB/m. SH0 -> S0 -> SH0
converted paths (gwsim.conversion) carry their coefficients, spreading and travel time in
their own pair terms (one converted ray per pair of line forces). The inverse FFT
gives exact fractional delays and, for SH1 and above, the dispersion of k_n(f).

Amplitudes are scaled so that the noise-free *reference echo* peaks at 1.0: the
pulse-echo A-scan of a straight free edge at normal incidence, 1 m from the generator, on
axis, monostatic, in the first listed mode (docs/design.md, "Amplitude unit").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gwcore.errors import NonFiniteSignalError
from scenarios import Scenario, Weld, reflectors

from ._synth_kernel import (
    STENCIL,
    assemble_linear_k,
    lagrange_table,
    node_pair_sums,
    sum_pairs,
    sum_pairs_linear_k,
)
from .conversion import converted_pair_terms
from .diffraction import calibrated_diffraction
from .excitation import burst_band, tone_burst
from .modes import cutoff_frequency, group_velocity, mode_order, transduction_factor, wavenumber
from .paths import RayPath
from .reflection import free_edge_sh0, free_edge_shn, s0_velocity
from .transducer import (
    PairTerms,
    direct_coupling,
    directivity,
    leg_pair_terms,
    pair_terms,
    pair_transfer,
    pulse_echo_beta,
)
from .tuning import pulse_echo_response
from .weld_modes import CoefficientTable, mode_matching, weld_cross_section

__all__ = [
    "REFERENCE_DISTANCE",
    "ModeBand",
    "Synthesizer",
    "record_lengths",
    "refuse_nonfinite",
    "weld_table",
]

#: Distance of the reference reflector from the generator, m: 1 m (docs/design.md,
#: "Amplitude unit").
REFERENCE_DISTANCE = 1.0
#: Spectral level below which burst bins are skipped, dB re the peak.
BAND_LEVEL_DB = -60.0
#: Relative distance above an SHn cut-off below which bins are not synthesised.
CUTOFF_GUARD = 0.01
#: Modes per layer and layers across the bead of the weld coefficients in the synthesis
#: (gwsim.weld_modes; within 0.003 of the converged |R| and |T| at 128 and 205 kHz,
#: docs/physics.md, section 5).
WELD_MODES = 8
WELD_LAYERS = 24
#: Upper frequencies of the weld tables are rounded up to a multiple of this, Hz, so
#: that scenarios (and sweep frequencies) with similar bands share one table.
WELD_TABLE_BUCKET = 100e3
#: Angle grid of the weld coefficients of a weld whose metal or heat-affected zone has
#: its own shear velocity (no reduced-frequency table), rad; linear in angle between:
#: within 0.02 at 99 % of the bins, but the narrow trapped-SH1 resonance moves with the
#: angle, so a few bins at it can be off by up to ~0.9 (docs/physics.md, section 5).
WELD_ANGLE_STEP = np.deg2rad(0.5)
#: Largest incidence the angle grid solves, rad (89.9 deg): nearer grazing ``sin^2``
#: rounds to 1 and the incident mode would count as cut off; beyond it the grid holds
#: this node's value, which is continuous with the near-total grazing reflection.
WELD_MAX_ANGLE = np.deg2rad(89.9)

#: Phase, rad, that the slowest-varying factor of the pair sum may turn between two
#: frequency nodes of the SH0 synthesis (:meth:`Synthesizer.transfer_sum`): the 8-point
#: Lagrange stencil then carries it within 1.1e-3 (-59 dB) to every bin.
NODE_PHASE = 1.0
#: Largest node spacing, bins.
MAX_NODE_STEP = 64
#: How :meth:`Synthesizer.transfer_sum` evaluates the near-field pair sum of SH0:
#: "nodes" (on coarse frequency nodes, then interpolated) or "exact" (at every bin).
PAIR_SUMS = ("nodes", "exact")

#: Normal-incidence weld tables of this process, keyed by the bead, material and band
#: (a function of the key only, so every worker builds the same table).
_WELD_TABLES: dict[tuple[object, ...], CoefficientTable] = {}


def _uniform_velocity(weld: Weld, c_t: float) -> bool:
    """Every layer of the weld has the plate's shear velocity (reduced-frequency table)."""
    metal = weld.metal_shear_velocity in (None, c_t)
    haz = weld.haz_width == 0.0 or weld.haz_shear_velocity in (None, c_t)
    return metal and haz


def weld_table(
    weld: Weld, *, thickness: float, c_t: float, density: float, f_max: float
) -> CoefficientTable:
    """The cached :class:`gwsim.weld_modes.CoefficientTable` of a weld up to f_max (Hz).

    The key is the bead and its materials (not the weld's path: welds of one profile
    share a table), the plate and ``f_max`` rounded up to WELD_TABLE_BUCKET.
    """
    top = float(np.ceil(f_max / WELD_TABLE_BUCKET) * WELD_TABLE_BUCKET)
    bead = tuple(getattr(weld, f.name) for f in fields(weld) if f.name != "path")
    key = (bead, thickness, c_t, density, top, WELD_MODES, WELD_LAYERS)
    hit = _WELD_TABLES.get(key)
    if hit is None:
        section = weld_cross_section(
            weld, thickness=thickness, c_t=c_t, density=density, n_layers=WELD_LAYERS
        )
        hit = CoefficientTable.build(
            section, f_max=top, thickness=thickness, c_t=c_t, density=density, n_modes=WELD_MODES
        )
        _WELD_TABLES[key] = hit
    return hit


@dataclass(frozen=True)
class _Factors:
    length: NDArray[np.float64]
    pairs: PairTerms
    weight: NDArray[np.float64]
    scalar: NDArray[np.complex128]
    row: NDArray[np.int64]
    rows: NDArray[np.complex128]
    #: -1 or the row of ``smooth_rows`` (m, n_nodes): a coefficient smooth in frequency
    #: (diffraction) evaluated on the frequency nodes only (``smooth_k`` of _factors)
    smooth_row: NDArray[np.int64] | None = None
    smooth_rows: NDArray[np.complex128] | None = None


@dataclass(frozen=True)
class _NodeFactors:
    factors: _Factors
    #: largest spread of a path's pair distances plus sinc arguments, m
    spread: float


@dataclass(frozen=True)
class ModeBand:
    """Per-mode quantities on the synthesis frequency bins.

    Attributes
    ----------
    name : str
        "SH0", "SH1", ...
    n : int
        Mode order.
    k : (nb,) float
        Wavenumber k_n(f), rad/m (0 below cut-off).
    gain : (nb,) float
        Transduction factor T_n(f) (0 below cut-off), dimensionless.
    c_group : float
        Group velocity at the excitation centre frequency, m/s (NaN below cut-off).
    linear_k : (k0, dk) or None
        When k is linear in the bin index (SH0), its first value and step, rad/m.
    green : (nb,) complex
        ``sqrt(k / k_ref) exp(i pi/4)``: the frequency factor of the 2D Green's function
        (velocity reception), k_ref = 2 pi f0 / c_T; 0 below cut-off.
    """

    name: str
    n: int
    k: NDArray[np.float64]
    gain: NDArray[np.float64]
    c_group: float
    linear_k: tuple[float, float] | None = None
    green: NDArray[np.complex128] = field(default_factory=lambda: np.zeros(0, np.complex128))


def refuse_nonfinite(mode: ModeBand, *spectra: NDArray[np.complex128], where: str = "") -> None:
    """Raise :class:`NonFiniteSignalError` naming the mode if a spectrum of it holds NaN
    or Inf (``where`` prefixes the message, e.g. the sweep's frequency)."""
    if not all(np.isfinite(h).all() for h in spectra):
        raise NonFiniteSignalError(
            f"{where}the {mode.name} signal holds NaN or Inf (a defect of the model)"
        )


@dataclass(frozen=True)
class _Wedges:
    """The :class:`gwsim.paths.Diffraction` fields of several paths as arrays."""

    phi_in: NDArray[np.float64]
    phi_out: NDArray[np.float64]
    r_in: NDArray[np.float64]
    r_out: NDArray[np.float64]


def _wedges(paths: Sequence[RayPath]) -> _Wedges:
    """Wedge angles (rad) and leg lengths (m) of diffraction paths, one row per path."""
    ds = [p.diffraction for p in paths if p.diffraction is not None]
    if len(ds) != len(paths):
        raise ValueError("_wedges takes diffraction paths only")
    return _Wedges(
        phi_in=np.array([d.phi_in for d in ds], dtype=np.float64),
        phi_out=np.array([d.phi_out for d in ds], dtype=np.float64),
        r_in=np.array([d.r_in for d in ds], dtype=np.float64),
        r_out=np.array([d.r_out for d in ds], dtype=np.float64),
    )


def record_lengths(scenario: Scenario) -> tuple[int, int, int]:
    """Samples of the record, of the reference echo's record, and the FFT length.

    The FFT is padded so that the tail of the latest arrival (the burst convolved with
    the two PPM arrays, ~ (cycles + 4P) periods) does not wrap round into the record; the
    reference echo (2 m of path in the ranging mode) gets a record of its own length, so
    that it is whole whatever the acquisition duration.

    Returns
    -------
    (n_time, n_reference, nfft) : samples at ``acquisition.sample_rate``; nfft a power
    of two
    """
    s = scenario
    acq, exc = s.acquisition, s.excitation
    fs = acq.sample_rate
    n_time = int(round(acq.duration * fs))
    tail = (exc.cycles + 4 * s.transducer.periods + 8) / exc.frequency
    c_ref = float(
        group_velocity(
            mode_order(acq.modes[0]),
            exc.frequency,
            s.plate.thickness,
            s.material.shear_velocity,
        )
    )
    if not c_ref > 0:
        c_ref = s.material.shear_velocity
    n_reference = int(np.ceil((2 * REFERENCE_DISTANCE / c_ref + tail) * fs))
    n_needed = max(n_time + tail * fs, n_reference)
    return n_time, n_reference, int(2 ** np.ceil(np.log2(n_needed)))


class Synthesizer:
    """Builds A-scans of one scenario from lists of :class:`gwsim.paths.RayPath`.

    Parameters
    ----------
    scenario : Scenario
        Provides material, plate thickness, welds, transducer, excitation, acquisition.
    pair_sum : {"nodes", "exact"}
        How the near-field pair sum of a non-dispersive mode (SH0) is evaluated
        (:meth:`transfer_sum`): on frequency nodes and interpolated (the default, within
        -59 dB of "exact" by construction and -40 dB by test), or at every bin.
    """

    def __init__(self, scenario: Scenario, *, pair_sum: str = "nodes") -> None:
        if pair_sum not in PAIR_SUMS:
            raise ValueError(f"pair_sum must be one of {PAIR_SUMS}, got {pair_sum!r}")
        self.pair_sum = pair_sum
        s = scenario
        self.scenario = s
        acq, exc = s.acquisition, s.excitation
        self.fs = acq.sample_rate
        self.excitation = tone_burst(exc.frequency, exc.cycles, exc.window, self.fs)
        self.n_time, self.n_reference, self.nfft = record_lengths(s)
        freqs = np.fft.rfftfreq(self.nfft, 1.0 / self.fs)
        f_lo, f_hi = burst_band(
            exc.frequency, exc.cycles, exc.window, BAND_LEVEL_DB, f_max=self.fs / 2
        )
        self.bins = np.nonzero((freqs >= max(f_lo, freqs[1])) & (freqs <= f_hi))[0]
        self.freqs = freqs[self.bins]
        self.omega = 2 * np.pi * self.freqs
        self.spectrum = np.fft.rfft(self.excitation, self.nfft)[self.bins]
        if s.transducer.q_factor > 0.0:  # tuned coils of transmitter and receiver
            t = s.transducer
            self.spectrum = self.spectrum * pulse_echo_response(
                self.freqs, t.tuned_frequency, t.q_factor
            )
        c_t, d = s.material.shear_velocity, s.plate.thickness
        self.modes = tuple(self._mode_band(m, c_t, d) for m in acq.modes)
        self._restrict_to_response_band(freqs, c_t, d)
        self._weld_cache: dict[
            tuple[int, int, int], tuple[NDArray[np.complex128], NDArray[np.complex128]]
        ] = {}
        self._direct_cache: dict[tuple[str, float, float], NDArray[np.complex128]] = {}
        refl = reflectors(s)
        self._weld_index = {
            int(i): int(g)
            for i, kd, g in zip(refl.id, refl.kind, refl.group, strict=False)
            if kd == "weld"
        }
        self.f0_bin = int(np.argmin(np.abs(self.freqs - exc.frequency)))
        self._att_np_per_m = s.material.attenuation_db * np.log(10) / 20.0
        ref = self._reference_spectrum()
        self.reference_f0 = float(np.abs(ref[self.f0_bin]))
        raw = self._to_time(self.spectrum * ref, self.n_reference)
        self.scale = float(np.max(np.abs(raw)))
        self.reference = raw / self.scale

    def _restrict_to_response_band(
        self, freqs: NDArray[np.floating[Any]], c_t: float, d: float
    ) -> None:
        """Keep the contiguous bins where some mode can respond within BAND_LEVEL_DB.

        Bound per bin: |E(f)| x T_n(f) x max over angle of |D(phi, k_n(f))|^2, the largest
        a single path of unit coefficients can carry (pulse-echo through the PPM
        wavenumber filter at its best angle). The PPM array rejects most of the 4-cycle
        burst's broad band, so this roughly halves the bins without changing any A-scan
        by more than BAND_LEVEL_DB re its peak bin.
        """
        phi = np.linspace(0.0, np.pi / 2, 361)
        bound = np.zeros(len(self.freqs))
        for mode in self.modes:
            dmax = np.zeros(len(self.freqs))
            for part in np.array_split(phi, 12):  # keeps the temporaries small
                dmax = np.maximum(
                    dmax, np.max(np.abs(self._directivity(part, mode.k)) ** 2, axis=0)
                )
            bound = np.maximum(bound, np.abs(self.spectrum) * mode.gain * dmax)
        keep = np.nonzero(bound >= bound.max() * 10.0 ** (BAND_LEVEL_DB / 20.0))[0]
        lo, hi = int(keep[0]), int(keep[-1]) + 1
        self.bins = self.bins[lo:hi]
        self.freqs = freqs[self.bins]
        self.omega = 2 * np.pi * self.freqs
        self.spectrum = self.spectrum[lo:hi]
        self.modes = tuple(self._mode_band(m.name, c_t, d) for m in self.modes)

    def _mode_band(self, name: str, c_t: float, d: float) -> ModeBand:
        n = mode_order(name)
        gain = transduction_factor(n, self.omega, d, c_t)
        # Bins within CUTOFF_GUARD of the cut-off carry the zero-group-velocity resonance
        # of SHn (T_n ~ 1/k_n): energy that never leaves the transducer in a finite
        # record. They are dropped rather than synthesised as a spurious late tail.
        gain = np.where(self.freqs > cutoff_frequency(n, d, c_t) * (1 + CUTOFF_GUARD), gain, 0.0)
        k = wavenumber(n, self.omega, d, c_t)
        linear: tuple[float, float] | None = None
        if len(k) > 1:
            dk = float(k[-1] - k[0]) / (len(k) - 1)  # well conditioned, unlike k[1] - k[0]
            line = k[0] + dk * np.arange(len(k))
            if np.max(np.abs(k - line)) <= 1e-12 * float(np.max(np.abs(k))):
                linear = (float(k[0]), dk)
        k_ref = 2 * np.pi * self.scenario.excitation.frequency / c_t
        green = np.sqrt(np.maximum(k, 0.0) / k_ref) * np.exp(0.25j * np.pi)
        return ModeBand(
            name=name,
            n=n,
            k=k,
            gain=gain,
            c_group=float(group_velocity(n, self.scenario.excitation.frequency, d, c_t)),
            linear_k=linear,
            green=np.asarray(green, dtype=np.complex128),
        )

    # ---- beam quantities ---------------------------------------------------------------
    @property
    def ranging_mode(self) -> ModeBand:
        """The first listed mode, used for ranging and for the reference echo."""
        return self.modes[0]

    def beta(self) -> float:
        """-3 dB half-angle of the pulse-echo beam at the centre frequency, rad."""
        t = self.scenario.transducer
        k0 = float(self.ranging_mode.k[self.f0_bin])
        return pulse_echo_beta(
            wavelength=t.wavelength, periods=t.periods, aperture=t.aperture, k=k0
        )

    # ---- transfer functions ------------------------------------------------------------
    def _directivity(
        self, phi: NDArray[np.float64], k: NDArray[np.float64]
    ) -> NDArray[np.complex128]:
        t = self.scenario.transducer
        return directivity(
            phi[:, None],
            k[None, :],
            wavelength=t.wavelength,
            periods=t.periods,
            aperture=t.aperture,
        )

    def _edge(self, mode: ModeBand, theta: NDArray[np.float64]) -> NDArray[np.complex128]:
        """Free-edge coefficient of ``mode`` at incidence angles ``theta`` (rad)."""
        nu = self.scenario.material.poisson_ratio
        if mode.n == 0:
            r = free_edge_sh0(theta, nu)
        else:
            r = free_edge_shn(mode.n, theta, nu)
        return np.asarray(r, dtype=np.complex128)

    def _weld_node(
        self, mode: ModeBand, weld: int, j: int
    ) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
        """Same-mode R, T of a weld with its own metal / HAZ velocity at angle node j:
        mode matching at the synthesis bins (cached per worker)."""
        key = (weld, mode.n, j)
        hit = self._weld_cache.get(key)
        if hit is None:
            s = self.scenario
            d, c_t, rho = s.plate.thickness, s.material.shear_velocity, s.material.density
            section = weld_cross_section(
                s.welds[weld], thickness=d, c_t=c_t, density=rho, n_layers=WELD_LAYERS
            )
            res = mode_matching(
                section,
                omega=self.omega,
                thickness=d,
                c_t=c_t,
                density=rho,
                n_modes=max(WELD_MODES, mode.n + 1),
                theta=min(j * WELD_ANGLE_STEP, WELD_MAX_ANGLE),
                incident=[mode.n],
            )
            hit = (res.R[:, mode.n, mode.n].copy(), res.T[:, mode.n, mode.n].copy())
            self._weld_cache[key] = hit
        return hit

    def _weld(
        self, mode: ModeBand, weld_id: int, theta: float, reflect: bool
    ) -> NDArray[np.complex128]:
        """Same-mode weld R or T at incidence ``theta`` (rad) on the synthesis bins.

        Multimode mode matching (gwsim.weld_modes, docs/physics.md, section 5): with one
        shear velocity in the weld, its normal-incidence table at the reduced frequency
        of ``theta`` (exact in angle); otherwise mode matching on an angle grid of
        WELD_ANGLE_STEP, linear in angle. Both cached per worker."""
        weld = self._weld_index[weld_id]
        s = self.scenario
        th = min(max(theta, 0.0), np.pi / 2)
        if _uniform_velocity(s.welds[weld], s.material.shear_velocity):
            table = weld_table(
                s.welds[weld],
                thickness=s.plate.thickness,
                c_t=s.material.shear_velocity,
                density=s.material.density,
                f_max=float(self.freqs[-1]),
            )
            r, t = table.coefficients(mode.n, mode.n, self.omega, th)
            return r if reflect else t
        x = th / WELD_ANGLE_STEP
        j = int(np.floor(x))
        w = x - j
        lo = self._weld_node(mode, weld, j)[0 if reflect else 1]
        if w == 0.0:
            return lo
        hi = self._weld_node(mode, weld, j + 1)[0 if reflect else 1]
        return (1.0 - w) * lo + w * hi

    def _factors(
        self,
        mode: ModeBand,
        paths: Sequence[RayPath],
        sensor_angle: float,
        smooth_k: NDArray[np.float64] | None = None,
    ) -> _Factors:
        """Per-path quantities shared by the NumPy reference and the compiled kernel.

        Free-edge coefficients and diffraction coefficients are evaluated in one vectorised call
        each for all the paths of the A-scan. With ``smooth_k`` (rad/m, the frequency
        nodes of the SH0 synthesis) the diffraction coefficients, smooth in frequency, are
        evaluated there only, into ``smooth_row`` / ``smooth_rows``, instead of ``rows``.
        """
        n = len(paths)
        nb = len(self.freqs)
        L = np.array([p.length for p in paths], dtype=np.float64)
        dep = np.array([p.departure for p in paths], dtype=np.float64) - sensor_angle
        # the receiver pattern is evaluated toward where the wave comes from
        arr = np.array([p.arrival for p in paths], dtype=np.float64) + np.pi - sensor_angle
        order = np.array([p.order for p in paths], dtype=np.int64)
        pairs = self._pair_terms(paths, L, dep, arr, order, sensor_angle)
        edge_path: list[int] = []
        edge_theta: list[float] = []
        freq_dep: dict[int, NDArray[np.complex128]] = {}
        diffracted: dict[float, list[int]] = {}
        no_conversion: list[int] = []  # converted paths of SHn > 0: zero
        for i, p in enumerate(paths):
            c: NDArray[np.complex128] | None = None
            if p.kind == "conversion" and mode.n > 0:
                no_conversion.append(i)  # SHn>0 convert to Lamb modes (not modelled), not S0
            for rid, theta, on_weld in zip(
                () if p.kind == "conversion" else p.reflectors,
                p.incidence,
                p.weld_reflections,
                strict=False,
            ):
                if on_weld:
                    w = self._weld(mode, rid, theta, True)
                    c = w if c is None else c * w
                else:
                    edge_path.append(i)
                    edge_theta.append(theta)
            for rid, theta in p.crossings:
                w = self._weld(mode, rid, theta, False)
                c = w if c is None else c * w
            if c is not None:
                freq_dep[i] = c
            if p.diffraction is not None:
                diffracted.setdefault(p.diffraction.wedge_n, []).append(i)
            if p.kind == "direct":
                # exact coupling of the two footprints (a dummy unit pair in ``pairs``)
                off = (float(L[i] * np.cos(dep[i])), float(L[i] * np.sin(dep[i])))
                c = self._direct(mode, off) if c is None else c * self._direct(mode, off)
                freq_dep[i] = c
        scalar = np.ones(n, dtype=np.complex128)
        if edge_path:
            r = self._edge(mode, np.asarray(edge_theta))
            np.multiply.at(scalar, np.asarray(edge_path), r)
        if no_conversion:  # (an SH0 converted path's coefficient is in its pair terms)
            scalar[np.asarray(no_conversion)] = 0.0
        # the diffraction coefficient (UTD continuous with the elastic GO plus the
        # full-wave correction, gwsim.diffraction.calibrated_diffraction) is evaluated
        # where the mode propagates (k > 0); below an SHn cut-off the diffracted path
        # carries nothing, like every other path (gain 0 there). SHn > 0: R = +1 faces,
        # the same correction with k = k_n.
        kd = mode.k if smooth_k is None else smooth_k
        live = kd > 0.0
        nu = self.scenario.material.poisson_ratio if mode.n == 0 else None
        smooth: dict[int, NDArray[np.complex128]] = {}
        for wedge_n, idx in diffracted.items():
            wedges = _wedges([paths[i] for i in idx])
            d = np.zeros((len(idx), len(kd)), dtype=np.complex128)
            d[:, live] = calibrated_diffraction(
                wedges.phi_in[:, None],
                wedges.phi_out[:, None],
                wedge_n,
                kd[None, live],
                wedges.r_in[:, None],
                wedges.r_out[:, None],
                nu,
            )
            into = freq_dep if smooth_k is None else smooth
            for j, i in enumerate(idx):
                into[i] = d[j] if i not in into else into[i] * d[j]
        smooth_row = np.full(n, -1, dtype=np.int64)
        smooth_rows = np.zeros((len(smooth), len(kd)), dtype=np.complex128)
        for j, i in enumerate(sorted(smooth)):
            smooth_row[i] = j
            smooth_rows[j] = smooth[i]
        row = np.full(n, -1, dtype=np.int64)
        rows = np.zeros((len(freq_dep), nb), dtype=np.complex128)
        for j, i in enumerate(sorted(freq_dep)):
            row[i] = j
            rows[j] = freq_dep[i]
        # attenuation per metre of path (a converted path: its geometric length)
        geo = np.array(
            [p.length if p.conversion is None else p.conversion.geometric_length for p in paths],
            dtype=np.float64,
        )
        weight = np.exp(-self._att_np_per_m * geo)  # spreading is in the pair amplitudes
        return _Factors(L, pairs, weight, scalar, row, rows, smooth_row, smooth_rows)

    def _pair_terms(
        self,
        paths: Sequence[RayPath],
        L: NDArray[np.float64],
        dep: NDArray[np.float64],
        arr: NDArray[np.float64],
        order: NDArray[np.int64],
        sensor_angle: float,
    ) -> PairTerms:
        """Near-field PPM pair terms of every path (gwsim.transducer.pair_terms).

        Image-source paths use the unfolded geometry with their number of mirrors,
        diffracted paths the two legs through the vertex, and the direct path one unit
        pair (its exact footprint coupling is a frequency-dependent row, :meth:`_direct`).
        """
        t = self.scenario.transducer
        w, p_, a_ = t.wavelength, t.periods, t.aperture
        out = pair_terms(L, dep, arr, order, wavelength=w, periods=p_, aperture=a_)
        fields_ = [np.array(a) for a in (out.amp, out.dist, out.sin_tx, out.sin_rx, out.fresnel)]
        conv = [
            (i, p.departure, p.conversion) for i, p in enumerate(paths) if p.conversion is not None
        ]
        if conv:
            # one converted ray per pair of line forces, coefficients included
            a_s0 = s0_velocity(1.0, self.scenario.material.poisson_ratio)
            for i, departure, central in conv:
                terms = converted_pair_terms(
                    departure,
                    central,
                    sensor_angle,
                    wavelength=w,
                    periods=p_,
                    aperture=a_,
                    a=a_s0,
                )
                for f_, v in zip(fields_, terms, strict=True):
                    f_[i] = v
        dif = [i for i, p in enumerate(paths) if p.diffraction is not None]
        if dif:
            wedges = _wedges([paths[i] for i in dif])
            legs = leg_pair_terms(
                wedges.r_in, dep[dif], wedges.r_out, arr[dif], wavelength=w, periods=p_, aperture=a_
            )
            for f_, v in zip(
                fields_, (legs.amp, legs.dist, legs.sin_tx, legs.sin_rx, legs.fresnel), strict=True
            ):
                f_[dif] = v
        direct = [i for i, p in enumerate(paths) if p.kind == "direct"]
        for i in direct:
            for f_ in fields_:
                f_[i] = 0.0
            fields_[0][i, 0] = 1.0
        return PairTerms(*fields_)

    def _direct(self, mode: ModeBand, offset: tuple[float, float]) -> NDArray[np.complex128]:
        """Exact footprint-to-footprint coupling of the direct path (cached per offset).

        The offset (m, from the path's length and departure, so with ~1e-16 m of rounding
        that differs between poses) is rounded to 1e-12 m and the coupling computed from
        the rounded value: the cached result then does not depend on which pose filled
        the cache first, and a dataset is bit-identical for any number of workers."""
        off = (round(offset[0], 12), round(offset[1], 12))
        key = (mode.name, *off)
        hit = self._direct_cache.get(key)
        if hit is None:
            t = self.scenario.transducer
            hit = direct_coupling(
                mode.k, off, wavelength=t.wavelength, periods=t.periods, aperture=t.aperture
            )
            self._direct_cache[key] = hit
        return hit

    def path_transfer(
        self, mode: ModeBand, paths: Sequence[RayPath], sensor_angle: float
    ) -> NDArray[np.complex128]:
        """Transfer function of every path, shape (n_paths, n_bins), without E(f).

        The readable NumPy form of docs/physics.md, section 8 (the compiled kernel used by
        :meth:`ascan` is tested against it).

        Parameters
        ----------
        mode : ModeBand
        paths : sequence of RayPath
        sensor_angle : float
            World direction of the generator's (and receivers') wave axis, rad.
        """
        nb = len(self.freqs)
        if len(paths) == 0:
            return np.zeros((0, nb), dtype=np.complex128)
        fa = self._factors(mode, paths, sensor_angle)
        k = mode.k
        h = pair_transfer(fa.pairs, k, self.scenario.transducer.aperture)
        h *= (mode.gain * mode.green)[None, :]
        coef = np.ones((len(paths), nb), dtype=np.complex128) * fa.scalar[:, None]
        has = fa.row >= 0
        coef[has] *= fa.rows[fa.row[has]]
        return np.asarray(h * coef * fa.weight[:, None], dtype=np.complex128)

    def transfer_sum(
        self, mode: ModeBand, paths: Sequence[RayPath], sensor_angle: float
    ) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
        """Sum over paths of :meth:`path_transfer` and each path's value at f0 (compiled).

        For a non-dispersive mode (SH0) with ``pair_sum="nodes"`` the pair sums are
        evaluated on coarse frequency nodes (:meth:`_transfer_sum_nodes`); otherwise at
        every bin.
        """
        nb = len(self.freqs)
        if len(paths) == 0:
            return np.zeros(nb, dtype=np.complex128), np.zeros(0, dtype=np.complex128)
        if mode.linear_k is not None and self.pair_sum == "nodes":
            return self._transfer_sum_nodes(mode, paths, sensor_angle)
        fa = self._factors(mode, paths, sensor_angle)
        w = self.scenario.transducer.aperture
        pt = fa.pairs
        if mode.linear_k is not None:
            k0, dk = mode.linear_k
            total, at_f0 = sum_pairs_linear_k(
                k0, dk, mode.gain, pt.amp, pt.dist, pt.sin_tx, pt.sin_rx, pt.fresnel,
                fa.weight, fa.scalar, fa.row, fa.rows, w, self.f0_bin,
            )  # fmt: skip
        else:
            total, at_f0 = sum_pairs(
                mode.k, mode.gain, pt.amp, pt.dist, pt.sin_tx, pt.sin_rx, pt.fresnel,
                fa.weight, fa.scalar, fa.row, fa.rows, w, self.f0_bin,
            )  # fmt: skip
        return total * mode.green, at_f0 * mode.green[self.f0_bin]

    def _transfer_sum_nodes(
        self, mode: ModeBand, paths: Sequence[RayPath], sensor_angle: float
    ) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
        """:meth:`transfer_sum` of SH0 with the pair sums on frequency nodes.

        Each path's pair sum is ``exp(-i k c) B(k)`` with c the middle of its pairs'
        distances; B varies with k only on the scale ``1 / x`` of the spread x of those
        distances about c (at most the two arrays' half-lengths) plus the sinc arguments:
        the array factor is smooth in frequency, the phase ``k c`` is not. B is evaluated
        on nodes NODE_PHASE / (x dk) bins apart (``node_pair_sums``), the diffraction
        coefficients too, and both are carried to every bin by an 8-point Lagrange
        stencil (``assemble_linear_k``); the phase, the transduction and the
        frequency-dependent weld and direct-path coefficients, which need not be smooth
        (a trapped-mode resonance is a few bins wide), are applied at every bin.
        """
        k0, dk = mode.linear_k  # type: ignore[misc]
        bound = self._pair_spread_bound()
        step = self._node_step(dk, bound)
        fa, nodes, centre = self._node_sums(mode, paths, sensor_angle, k0, dk, step)
        if fa.spread > bound:  # a geometry beyond the bound: nodes as close as it needs
            step = self._node_step(dk, fa.spread)
            fa, nodes, centre = self._node_sums(mode, paths, sensor_angle, k0, dk, step)
        total, at_f0 = assemble_linear_k(
            nodes, step, lagrange_table(step), k0, dk, centre, mode.gain, fa.factors.scalar,
            fa.factors.weight, fa.factors.row, fa.factors.rows, self.f0_bin,
        )  # fmt: skip
        return total * mode.green, at_f0 * mode.green[self.f0_bin]

    def _pair_spread_bound(self) -> float:
        """Bound (m) of a path's spread of pair distances about their middle plus the
        sinc arguments: the two arrays' half-lengths (triangle inequality; Fermat for
        converted rays) and half the aperture at each end."""
        t = self.scenario.transducer
        return float(t.periods * t.wavelength + t.aperture)

    @staticmethod
    def _node_step(dk: float, spread: float) -> int:
        """Node spacing in bins: the phase ``spread * dk * step`` at most NODE_PHASE."""
        if spread * dk * MAX_NODE_STEP <= NODE_PHASE:
            return MAX_NODE_STEP
        return max(1, int(NODE_PHASE / (spread * dk)))

    def _node_sums(
        self,
        mode: ModeBand,
        paths: Sequence[RayPath],
        sensor_angle: float,
        k0: float,
        dk: float,
        step: int,
    ) -> tuple[_NodeFactors, NDArray[np.complex128], NDArray[np.float64]]:
        """Factors, node values of ``B`` (diffraction included) and centres (m)."""
        nb = len(self.freqs)
        lead = STENCIL // 2 - 1
        n_nodes = (nb - 1) // step + STENCIL
        k_nodes = k0 + (np.arange(n_nodes) - lead) * step * dk
        fa = self._factors(mode, paths, sensor_angle, smooth_k=k_nodes)
        pt = fa.pairs
        live = pt.amp != 0.0
        has = live.any(axis=1)
        d_hi = np.where(live, pt.dist, -np.inf).max(axis=1)
        d_lo = np.where(live, pt.dist, np.inf).min(axis=1)
        centre = np.where(has, (d_hi + d_lo) / 2.0, 0.0)
        half = self.scenario.transducer.aperture / 2.0
        spread = np.where(has, (d_hi - d_lo) / 2.0, 0.0)
        spread += half * (np.abs(pt.sin_tx).max(axis=1) + np.abs(pt.sin_rx).max(axis=1))
        nodes = node_pair_sums(
            float(k_nodes[0]), step * dk, n_nodes, pt.amp, pt.dist, pt.sin_tx, pt.sin_rx,
            pt.fresnel, centre, 2.0 * half,
        )  # fmt: skip
        assert fa.smooth_row is not None and fa.smooth_rows is not None
        d = fa.smooth_row >= 0
        nodes[d] *= fa.smooth_rows[fa.smooth_row[d]]
        return _NodeFactors(fa, float(spread.max())), nodes, centre

    def _reference_spectrum(self) -> NDArray[np.complex128]:
        mode = self.ranging_mode
        L = 2 * REFERENCE_DISTANCE
        t = self.scenario.transducer
        pairs = pair_terms(
            L, 0.0, 0.0, 1, wavelength=t.wavelength, periods=t.periods, aperture=t.aperture
        )
        h = pair_transfer(pairs, mode.k, t.aperture)[0]
        att = np.exp(-self._att_np_per_m * L)
        r_normal = complex(self._edge(mode, np.zeros(1))[0])  # free edge, normal incidence
        return np.asarray(h * mode.gain * mode.green * r_normal * att, dtype=np.complex128)

    def _to_time(self, spec: NDArray[np.complex128], n: int | None = None) -> NDArray[np.float64]:
        """Samples 0..n-1 (default: the record) of the signal with spectrum ``spec``."""
        full = np.zeros(self.nfft // 2 + 1, dtype=np.complex128)
        full[self.bins] = spec
        return np.fft.irfft(full, self.nfft)[: self.n_time if n is None else n]

    # ---- public ------------------------------------------------------------------------
    def ascan(
        self, paths: Sequence[RayPath], sensor_angle: float
    ) -> tuple[NDArray[np.float64], list[tuple[str, RayPath, float, float]]]:
        """Noise-free A-scan of one receiver and the truth rows of its arrivals.

        Returns
        -------
        signal : (n_time,) float64
            In reference units (the reference echo peaks at 1).
        arrivals : list of (mode, path, time s, amplitude)
            One row per path and mode; time is the group delay L / c_g(f0); amplitude is
            |transfer(f0)| relative to the reference echo's.
        """
        total = np.zeros(len(self.freqs), dtype=np.complex128)
        rows: list[tuple[str, RayPath, float, float]] = []
        for mode in self.modes:
            if mode.n > 0 and any(p.kind == "conversion" for p in paths):
                paths_m: Sequence[RayPath] = [p for p in paths if p.kind != "conversion"]
            else:
                paths_m = paths
            h_sum, h_f0 = self.transfer_sum(mode, paths_m, sensor_angle)
            refuse_nonfinite(mode, h_sum, h_f0)
            total += h_sum
            amp = np.abs(h_f0) / self.reference_f0
            for p, a in zip(paths_m, amp, strict=False):
                rows.append((mode.name, p, p.length / mode.c_group, float(a)))
        return self._to_time(self.spectrum * total) / self.scale, rows
