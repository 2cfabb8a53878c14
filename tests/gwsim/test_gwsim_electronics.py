"""Receiver electronics: noise level, dead zone, digitiser (docs/physics.md, section 9)."""

from __future__ import annotations

import numpy as np
import pytest

from gwsim.electronics import SATURATION_LEVEL, Electronics, quantise


def _elec(**kw: float) -> Electronics:
    base = dict(noise_sigma=0.0, dead_zone=0.0, bits=0, frequency=128e3)
    base.update(kw)
    return Electronics(**base)  # type: ignore[arg-type]


def test_noise_rms_matches_snr() -> None:
    """SNR = 20 log10(reference peak / noise RMS) with the reference peak = 1 (definition)."""
    snr_db = 30.0
    e = _elec(noise_sigma=10 ** (-snr_db / 20))
    t = np.arange(200_000) / 10e6
    y = e.apply(np.zeros_like(t), t, np.random.default_rng(1))
    measured = 20 * np.log10(1.0 / y.std())
    assert measured == pytest.approx(snr_db, abs=0.05)


def test_same_stream_same_noise() -> None:
    e = _elec(noise_sigma=0.1)
    t = np.arange(1000) / 10e6
    a = e.apply(np.zeros_like(t), t, np.random.default_rng(7))
    b = e.apply(np.zeros_like(t), t, np.random.default_rng(7))
    assert np.array_equal(a, b)


def test_dead_zone_saturates_then_rings_down() -> None:
    """Before the dead zone the receiver sits at the rails; the ring-down envelope falls
    as exp(-(t - t_dz)/tau), tau = t_dz/10, so 5 tau later it is S e^-5 (closed form)."""
    dz = 60e-6
    e = _elec(dead_zone=dz)
    t = np.arange(20_000) / 10e6
    y = e.apply(np.zeros_like(t), t, np.random.default_rng(0))
    before = y[t < dz]
    assert np.all(
        np.abs(before[np.abs(np.sin(2 * np.pi * 128e3 * t[t < dz])) > 1e-9]) == SATURATION_LEVEL
    )
    carrier = np.sin(2 * np.pi * 128e3 * t)
    after = (t > dz) & (t < 2 * dz) & (np.abs(carrier) > 0.5)
    envelope = y[after] / carrier[after]
    expected = SATURATION_LEVEL * np.exp(-(t[after] - dz) / (dz / 10))
    assert np.allclose(envelope, expected, rtol=1e-9, atol=1e-12)
    assert np.max(np.abs(y[t > 3 * dz])) < 1e-6


def test_quantiser_levels() -> None:
    """An 8-bit mid-tread quantiser with auto full scale has 2^7 - 1 = 127 positive steps."""
    x = np.sin(np.linspace(0, 20, 5000))
    q = quantise(x, 8)
    step = np.max(np.abs(x)) / 127
    assert np.allclose(q / step, np.round(q / step))
    assert np.max(np.abs(q - x)) <= step / 2 + 1e-12
    assert len(np.unique(q)) <= 255
