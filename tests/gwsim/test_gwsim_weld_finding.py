"""The paper's section 4.1 finding on paper-weld-sweep-v1, from the weld model.

Paper (section 4.1, Fig. 12b): with the 25 mm PPM EMAT, SH0 dominates 100-175 kHz and
SH1 175-250 kHz; the weld echo appears only with SH1. Here nothing is set per mode: the
weld reflection comes from the multimode mode-matching model of the weld's cross-section
(gwsim.weld_modes), the mode selection from the PPM array factor and the transduction
factor. The detection threshold is ogm's default, -20 dB re the reference echo.

The finding depends on the bead (docs/physics.md, section 10; gwsim.weld_study): it
holds for the scenario's 1.75 mm cap, flush root (SH0 -49 dB at 128 kHz, SH1 -7 dB at
204.9 kHz), not for the 2 mm cap / 1 mm root used before (SH0 -19 dB: SH1 trapped under
the 13 mm bead couples back to SH0).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ogm
import scenarios
from gwsim import simulate_dataset
from gwsim.simulate import PoseSimulator
from gwsim.sweep import frequency_sweep

THRESHOLD_DB = ogm.MappingParams().threshold_db
WELD_RANGE = 0.25 - 0.05  # weld centre line x = 0.25 m, generator at x = 0.05 m


def _weld_echo_db(mode: str, f: float, **weld: float) -> float:
    """Largest first-order weld echo (truth amplitude at f0, dB re the same mode's
    reference echo) over the receivers; ``weld`` overrides keys of the first weld."""
    over = {"acquisition.modes": [mode], "excitation.frequency": f}
    over.update({f"weld.0.{k}": v for k, v in weld.items()})
    s = scenarios.load("paper-weld-sweep-v1", over)
    sim = PoseSimulator(s)
    angle, paths = sim.trace(0, 0)
    weld_ids = {
        int(i)
        for i, k in zip(scenarios.reflectors(s).id, scenarios.reflectors(s).kind, strict=True)
        if k == "weld"
    }
    best = 0.0
    for r in range(len(paths)):
        _, rows = sim.synth.ascan(paths[r], angle)
        for _m, p, _t, amp in rows:
            if p.order == 1 and p.reflectors[0] in weld_ids:
                best = max(best, amp)
    return 20 * np.log10(best)


def test_weld_echo_only_with_sh1() -> None:
    """Measured: SH0 -48.8 dB at 128 kHz, SH1 -7.4 dB at 204.9 kHz."""
    sh0 = _weld_echo_db("SH0", 128e3)
    sh1 = _weld_echo_db("SH1", 204.9e3)
    assert sh0 < THRESHOLD_DB - 3.0, sh0
    assert sh1 > THRESHOLD_DB + 5.0, sh1


def test_sh0_sees_the_2mm_cap_1mm_root_bead() -> None:
    """What the multimode model predicts for the bead used before (2 mm cap, 1 mm root):
    the SH0 weld echo at 128 kHz is above the threshold (-19.1 dB; the single-mode model
    gave -24.4 dB), so the paper's finding does not hold for that bead; SH1 at 204.9 kHz
    is -11.8 dB. The two numbers are regression values (the model's output when it was
    validated); the outside check of the weld coefficients behind them is the
    cross-section full wave of ``gwogm validate butt-weld`` (docs/validation.md)."""
    sh0 = _weld_echo_db("SH0", 128e3, cap_height=0.002, root_height=0.001)
    sh1 = _weld_echo_db("SH1", 204.9e3, cap_height=0.002, root_height=0.001)
    assert sh0 > THRESHOLD_DB  # the finding fails for this bead
    assert sh0 == pytest.approx(-19.1, abs=0.5)
    assert sh1 == pytest.approx(-11.8, abs=0.5)


def test_sh0_ascan_weld_echo_below_threshold_over_the_sh0_band() -> None:
    """The paper's Fig. 12b shows no weld echo anywhere in the SH0 band. The envelope
    peak of the SH0 weld echo's own A-scan (gwsim.weld_study.echo_db) stays below the
    threshold by > 10 dB at 100-175 kHz (measured -37 to -31 dB); the truth amplitude
    at f0 is not a detection level off the PPM phase match (a narrow trapped-SH1
    resonance at 145.5 kHz lifts it to -7.7 dB while the A-scan peak is -33.7 dB)."""
    from gwsim.weld_study import calibrate, echo_db

    s = scenarios.load("paper-weld-sweep-v1")
    for f in (100e3, 128e3, 145.5e3, 175e3):
        _truth, peak = echo_db(s.welds[0], calibrate(s, "SH0", f))
        assert peak < THRESHOLD_DB - 10.0, (f, peak)


def test_pipeline_finds_weld_with_sh1_not_sh0(tmp_path: Path) -> None:
    """Simulate, then extract echoes with ogm: SH1 at 205 kHz gives a forward echo at the
    weld's range; SH0 at 128 kHz gives none there but finds the far edge. The tolerance is
    3 cm: the weld is 2 cm wide and, with the EMATs 5 cm from the left edge, the weld echo
    merges with its weld-edge multiples (0.05 m and 0.10 m of extra path) into one group
    whose envelope peak lies up to ~3 cm beyond the first-order range."""
    found = {}
    for mode, f in (("SH0", 128e3), ("SH1", 204.9e3)):
        s = scenarios.load(
            "paper-weld-sweep-v1", {"acquisition.modes": [mode], "excitation.frequency": f}
        )
        path = simulate_dataset(s, tmp_path / f"{mode}.h5", workers=1, progress=False)
        e = ogm.extract_echoes(ogm.read_dataset(path), ogm.MappingParams(echoes_per_direction=4))
        fwd = np.asarray(e.range)[np.asarray(e.direction) == 1]
        found[mode] = fwd
    assert np.any(np.abs(found["SH1"] - WELD_RANGE) < 0.03), found["SH1"]
    assert not np.any(np.abs(found["SH0"] - WELD_RANGE) < 0.03), found["SH0"]
    assert np.any(np.abs(found["SH0"] - 0.95) < 0.05), found["SH0"]


def test_sweep_mode_dominance() -> None:
    """Received energy per mode over the sweep. The paper: SH0 dominant at 100-175 kHz,
    SH1 at 175-250 kHz. Untuned, the model's crossover lies at ~153 kHz: a surface force
    excites SH1 2 sqrt(k0/k1) = 2.53 times more strongly than SH0 at the SH1 phase match
    (normal-mode excitability with 2D spreading, docs/physics.md section 1). The
    scenario's transmit and receive coils are tuned at 128 kHz with Q = 2 (section 3a),
    which attenuates the SH1 band and moves the crossover to ~173 kHz, the paper's. The
    crossover is asserted to lie in 165-180 kHz. The paper's 5 kHz steps are kept
    around the crossover (150-190 kHz), 10 kHz steps away from it."""
    s = scenarios.load("paper-weld-sweep-v1")
    freqs = np.concatenate(
        [np.arange(100e3, 141e3, 10e3), np.arange(150e3, 191e3, 5e3), np.arange(200e3, 251e3, 10e3)]
    )
    res = frequency_sweep(s, freqs, progress=False)
    e0 = np.sum(res.modal["SH0"] ** 2, axis=1)
    e1 = np.sum(res.modal["SH1"] ** 2, axis=1)
    assert np.all(e0[freqs <= 150e3] > e1[freqs <= 150e3])
    assert np.all(e1[freqs >= 175e3] > e0[freqs >= 175e3])
    crossover = freqs[np.argmax(e1 > e0)]
    assert 165e3 < crossover <= 180e3


@pytest.mark.xfail(
    strict=True,
    reason="multimode weld model: the SH0 echo of paper-lab-plate-v1's 2 mm cap / 1 mm root "
    "weld reaches -18.0 dB at 128 kHz and -14.8 dB at 145.5 kHz (truth amplitude) at the "
    "poses next to the weld, above the -20 dB threshold (docs/physics.md, section 10); "
    "the scenario's bead is not changed here (a gated baseline)",
)
@pytest.mark.parametrize("f", [128e3, 145.5e3])
def test_sh0_weld_echo_below_threshold_on_lab_plate(f: float) -> None:
    """The SH0 echo of the butt weld in paper-lab-plate-v1 below the detection threshold
    at every pose (22 mm PPM at its SH0 frequency, and at 128 kHz): the single-mode model
    gave it (-21.4 and -29.9 dB); the multimode model does not (xfail reason)."""
    s = scenarios.load("paper-lab-plate-v1", {"excitation.frequency": f})
    sim = PoseSimulator(s)
    refl = scenarios.reflectors(s)
    weld_ids = {int(i) for i, k in zip(refl.id, refl.kind, strict=True) if k == "weld"}
    worst = -np.inf
    for pose in range(0, len(sim.poses), 6):
        for a in range(len(sim.arrangements)):
            angle, paths = sim.trace(pose, a)
            for r in range(len(paths)):
                _, rows = sim.synth.ascan(paths[r], angle)
                for _m, p, _t, amp in rows:
                    if p.order == 1 and p.reflectors[0] in weld_ids and amp > 0:
                        worst = max(worst, 20 * np.log10(amp))
    assert np.isfinite(worst)
    assert worst < THRESHOLD_DB, worst
