"""The SH0 synthesis on frequency nodes against the exact pair sum at every bin.

Truth: ``Synthesizer(pair_sum="exact")``, the near-field sum over the (2P)^2 pairs of
line forces at every frequency bin (itself checked against the readable NumPy form and a
brute-force Hankel-function sum in tests/gwsim/test_gwsim_synthesis.py). The issue's
bound is -40 dB: the rms of the difference of the two A-scans at most 1 % of the exact
A-scan's rms, on random plates, poses and near-field geometries.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from simcases import RECT_TOML, rectangle

import scenarios
from gwsim._synth_kernel import STENCIL, lagrange_table
from gwsim.simulate import PoseSimulator
from gwsim.synthesis import Synthesizer
from scenarios.generate import generate

BOUND = 0.01  # -40 dB, rms of the difference over rms of the exact A-scan


def _rect(
    path: str, *, order: int, arrangements: str = "[0.0]", periods: int = 6
) -> scenarios.Scenario:
    """simcases' 2 x 1 m rectangle with other arrangements and array lengths."""
    text = RECT_TOML.format(
        att=0.5,
        receivers="[[0.025, 0.04], [-0.025, 0.04]]",
        duration=1.2e-3,
        order=order,
        snr=200.0,
        step=0.02,
        path=path,
    ).replace("arrangements_deg = [0.0]", f"arrangements_deg = {arrangements}")
    text = text.replace("[transducer]\n", f"[transducer]\nperiods = {periods}\n")
    return scenarios.loads(text, source="test_node_synthesis")


def _errors(s: scenarios.Scenario, poses: list[int]) -> list[float]:
    """Relative rms difference, nodes vs exact, of every A-scan at the given poses."""
    sim = PoseSimulator(s)
    exact = Synthesizer(sim.synth.scenario, pair_sum="exact")
    assert sim.synth.pair_sum == "nodes"
    out = []
    for i in poses:
        for a in range(len(sim.arrangements)):
            angle, paths = sim.trace(i, a)
            for rx in paths:
                fast, rows_f = sim.synth.ascan(rx, angle)
                ref, rows_e = exact.ascan(rx, angle)
                out.append(float(np.sqrt(np.mean((fast - ref) ** 2) / np.mean(ref**2))))
                # the truth rows' arrival amplitudes (f0) agree to the same bound
                big = max(r[3] for r in rows_e)
                for (_, _, _, af), (_, _, _, ae) in zip(rows_f, rows_e, strict=True):
                    assert abs(af - ae) <= BOUND * big
    return out


@pytest.mark.parametrize("seed", [3, 11, 29])
def test_random_plates_match_the_exact_pair_sum(seed: int) -> None:
    """Generated suite plates (holes, welds, cut edges, conversion and diffraction paths)
    at random poses of their paths."""
    s = generate(seed).scenario
    rng = np.random.default_rng(seed)
    n = len(scenarios.robot_poses(s.robot))
    errs = _errors(s, sorted(rng.choice(n, size=min(3, n), replace=False).tolist()))
    assert max(errs) <= BOUND, f"worst {20 * math.log10(max(errs)):.1f} dB"


def test_near_field_geometries_match_the_exact_pair_sum() -> None:
    """Poses 7-12 cm from an edge and a corner, inside the arrays' Fresnel distance
    (~0.9 m), at 0/45/90 deg, to order 3: the widest spread of pair distances."""
    s = _rect(
        "[[0.07, 0.07], [0.12, 0.07], [1.93, 0.93]]", order=3, arrangements="[0.0, 45.0, 90.0]"
    )
    n = len(scenarios.robot_poses(s.robot))
    errs = _errors(s, [0, n // 2, n - 1])
    assert max(errs) <= BOUND, f"worst {20 * math.log10(max(errs)):.1f} dB"


def test_long_arrays_take_closer_nodes() -> None:
    """Ten-period arrays (a pair-distance spread of 0.25 m): the node step shrinks with
    the bound and the A-scans still match."""
    s = _rect("[[0.5, 0.5]]", order=1, periods=10)
    sim = PoseSimulator(s)
    mode = sim.synth.ranging_mode
    assert mode.linear_k is not None
    dk = mode.linear_k[1]
    assert sim.synth._node_step(dk, sim.synth._pair_spread_bound()) < sim.synth._node_step(dk, 0.15)
    assert max(_errors(s, [0])) <= BOUND


def test_lagrange_table_is_exact_for_degree_seven_and_bounded_for_phasors() -> None:
    """Closed forms: the 8-point stencil reproduces any polynomial of degree 7, and the
    error on exp(i h x) stays below prod|t - i| h^8 / 8! (the Lagrange remainder)."""
    step = 12
    w = lagrange_table(step)
    assert w.shape == (step, STENCIL)
    nodes = np.arange(STENCIL) - (STENCIL // 2 - 1)
    t = np.arange(step) / step
    rng = np.random.default_rng(0)
    c = rng.normal(size=STENCIL)
    poly = np.polynomial.polynomial.polyval
    np.testing.assert_allclose(w @ poly(nodes, c), poly(t, c), rtol=0, atol=1e-12)
    for h in (0.5, 1.0):
        err = np.abs(w @ np.exp(1j * h * nodes) - np.exp(1j * h * t))
        remainder = np.prod(np.abs(t[:, None] - nodes[None, :]), axis=1) * h**8 / 40320
        assert np.all(err <= remainder + 1e-15)


def test_exact_is_still_available_and_refuses_unknown_names() -> None:
    s = rectangle()
    with pytest.raises(ValueError, match="pair_sum"):
        Synthesizer(s, pair_sum="fast")
    assert Synthesizer(s, pair_sum="exact").pair_sum == "exact"
