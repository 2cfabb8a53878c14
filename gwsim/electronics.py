"""Receiver electronics: white noise, dead zone (saturation and ring-down), digitiser.

docs/physics.md, section 9. Signals are in reference units: the noise-free reference
echo (straight free edge at normal incidence, 1 m from the generator, on axis) peaks at
1.0, so the SNR in dB fixes the noise standard deviation directly:

    sigma = 10^(-snr_db / 20)        (SNR = peak of the reference echo / noise RMS)

The paper quotes ~30 dB for its miniaturised EMATs and ~36 dB for commercial ones
(section 4.2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from scenarios import Scenario

__all__ = ["Electronics", "SATURATION_LEVEL", "RINGDOWN_DECADES"]

#: Receiver saturation level in reference units (the amplifier clips at 4x the
#: reference echo). A stated modelling choice, not a published figure.
SATURATION_LEVEL = 4.0
#: Ring-down decay after the dead zone: e-folding time = dead_zone / RINGDOWN_DECADES.
#: With 10 the transient falls from saturation to -40 dB within ~0.5 dead-zone lengths.
RINGDOWN_DECADES = 10.0


@dataclass(frozen=True)
class Electronics:
    """Noise, dead zone and digitiser of one scenario.

    Attributes
    ----------
    noise_sigma : float
        Standard deviation of the white noise, reference units.
    dead_zone : float
        s; receiver blanked and saturated before this time (0 = none).
    bits : int
        Digitiser resolution; 0 = ideal.
    frequency : float
        Hz, centre frequency of the ring-down transient (the excitation frequency).
    """

    noise_sigma: float
    dead_zone: float
    bits: int
    frequency: float

    @classmethod
    def from_scenario(cls, s: Scenario) -> Electronics:
        return cls(
            noise_sigma=float(10.0 ** (-s.noise.snr_db / 20.0)),
            dead_zone=s.acquisition.dead_zone,
            bits=s.acquisition.bits,
            frequency=s.excitation.frequency,
        )

    def ringdown(self, time: NDArray[np.float64]) -> NDArray[np.float64]:
        """The transmit ring-down transient, reference units; 0 without a dead zone.

        ``r(t) = S exp(-(t - t_dz)/tau) sin(2 pi f0 t)``, tau = t_dz / RINGDOWN_DECADES,
        so its envelope crosses the saturation level S exactly at the end of the dead
        zone; the same shape in every A-scan (coherent).
        """
        if self.dead_zone <= 0:
            return np.zeros_like(time)
        tau = self.dead_zone / RINGDOWN_DECADES
        env = SATURATION_LEVEL * np.exp(-(time - self.dead_zone) / tau)
        return env * np.sin(2 * np.pi * self.frequency * time)

    def apply(
        self, clean: NDArray[np.float64], time: NDArray[np.float64], rng: np.random.Generator
    ) -> NDArray[np.float64]:
        """Received signal = digitise(clip(clean + noise + ring-down)).

        Parameters
        ----------
        clean : (n,) float, reference units
        time : (n,) float, s
        rng : numpy Generator, the per-pose stream (one draw of n normals per call)
        """
        y = clean + self.noise_sigma * rng.standard_normal(clean.shape[-1])
        if self.dead_zone > 0:
            y = y + self.ringdown(time)
            y = np.clip(y, -SATURATION_LEVEL, SATURATION_LEVEL)
            blank = time < self.dead_zone
            y[blank] = SATURATION_LEVEL * np.sign(np.sin(2 * np.pi * self.frequency * time[blank]))
        if self.bits > 0:
            y = quantise(y, self.bits)
        return y


def quantise(y: NDArray[np.float64], bits: int) -> NDArray[np.float64]:
    """Mid-tread quantiser with auto full scale (the A-scan's own peak), ``bits`` bits."""
    full = float(np.max(np.abs(y)))
    if full == 0.0:
        return y
    levels = 2 ** (bits - 1) - 1
    if levels < 1:
        return np.sign(y) * full
    q = full / levels
    return np.round(y / q) * q
