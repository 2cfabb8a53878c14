"""Full-wave reference (fullwave.solver, devito): grid setup and one small run.

Outside truths: the free-surface rules of the vacuum formulation (Zahradnik et al. 1993:
lambda = mu = 0 outside, harmonic mu on the shear-stress nodes, half the cell mass on an
edge), and the closed-form arrival of a normal-incidence edge echo, image distance
``sqrt((2L - x_R)^2 + y_R^2) / c_T`` plus half the burst (envelope peak).
"""

from __future__ import annotations

import numpy as np
import pytest

import scenarios
from gwsim.errors import SimulationInputError

devito = pytest.importorskip("devito")

from fullwave import (  # noqa: E402
    FullWaveSimulator,
    build_grid,
    material_arrays,
    points_per_wavelength,
)

#: Ray model vs full wave at normal incidence (issue 7 targets).
DT_TARGET_US = 0.5
DAMP_NORMAL_DB = 1.0
#: Full wave vs the far-field closed form: the PPM array's near field moves the envelope
#: peak of a bistatic echo at 0.2 m by ~0.7-0.9 us (docs/validation.md), so 1.0 us here;
#: the near-field ray model is checked against the exact 2D Green's-function sum in
#: tests/gwsim/test_gwsim_synthesis.py.
DT_CLOSED_FORM_US = 1.0

EDGE_TOML = """
id = "fw-small-edge-v1"
[material]
attenuation_db = 0.0
[plate]
outline = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.6], [0.0, 0.6]]
[acquisition]
duration = {duration}
max_order = 1
[robot]
arrangements_deg = [0.0]
path = [[0.8, 0.3]]
"""
#: Simulate only x >= 0.45 m, 0.1 <= y <= 0.5 m: three absorbing sides, the free edge at
#: x = 1 m (0.2 m ahead of the transducer) is the only reflector within the record.
CROP = (0.45, 1.0, 0.1, 0.5)
L_EDGE = 0.2


def _scenario(duration: float = 250e-6) -> scenarios.Scenario:
    return scenarios.loads(EDGE_TOML.format(duration=duration), source="test")


def test_grid_nodes_vacuum_and_harmonic_mu() -> None:
    """Edges fall half-way between nodes; vacuum outside; mu_xy = 0 on edges; b = 2/rho."""
    s = _scenario()
    g = build_grid(s, spacing=1e-3)
    h = g.spacing
    xs, ys = g.coords()
    # nodes at (i + 1/2) h: the edge x = 1.0 m lies half-way between two nodes
    assert np.allclose((xs / h) % 1.0, 0.5)
    assert g.absorbing == (0, 0, 0, 0)  # the whole closed plate: no absorbing layer
    m = material_arrays(s, g)
    mu0 = s.material.density * s.material.shear_velocity**2
    inside = (xs[:, None] > 0) & (xs[:, None] < 1.0) & (ys[None, :] > 0) & (ys[None, :] < 0.6)
    assert np.array_equal(m.solid, inside)
    assert np.all(m.mu[~inside] == 0) and np.all(m.lam[~inside] == 0)
    assert np.allclose(m.mu[inside], mu0)
    i_edge = int(np.searchsorted(xs, 1.0)) - 1  # last solid node column, x = 0.9995
    j = len(ys) // 2
    # shear stress node (i + 1/2, j + 1/2) on the edge: harmonic mean with vacuum = 0
    assert m.mu_xy[i_edge, j] == 0.0
    assert m.mu_xy[i_edge - 1, j] == pytest.approx(mu0)
    # normal velocity node on the edge: half the mass, buoyancy 2 / rho
    assert m.bx[i_edge, j] == pytest.approx(2.0 / s.material.density)
    assert m.bx[i_edge - 1, j] == pytest.approx(1.0 / s.material.density)
    assert m.bx[i_edge + 1, j] == 0.0
    assert points_per_wavelength(s, 1e-3) >= 10.0
    with pytest.raises(SimulationInputError, match="points per shortest"):
        build_grid(s, spacing=2e-3)


def test_time_step_keeps_leapfrog_dispersion_small() -> None:
    """The leapfrog's closed-form dispersion ``sin(omega dt/2)/(dt/2) = c k`` gives a group
    velocity ``c / cos(omega dt/2)``, (omega dt)^2/8 fast: at most 1e-4 at f0 (0.05 us over
    500 us), i.e. 3 steps per 0.1 us sample here, whatever h."""
    from fullwave import TIME_DISPERSION

    s = _scenario()
    for h in (1e-3, 0.5e-3):
        g = build_grid(s, spacing=h)
        w_dt = 2 * np.pi * s.excitation.frequency * g.dt
        assert 1.0 / np.cos(w_dt / 2) - 1.0 <= TIME_DISPERSION * 1.01
        assert g.dt * g.substeps * s.acquisition.sample_rate == pytest.approx(1.0)
    assert build_grid(s, spacing=1e-3).substeps == 3


def test_half_step_velocity_samples_are_advanced() -> None:
    """Receivers read v at (n - 1/2) dt; the output at sample times m / fs is that
    sequence advanced by dt / 2 (band-limited), not delayed."""
    sim = FullWaveSimulator(_scenario(), spacing=1e-3, crop=CROP)
    dt = sim.grid.dt
    n = sim.n_time * sim.grid.substeps

    def burst(t: np.ndarray) -> np.ndarray:
        return np.exp(-(((t - 20e-6) / 3e-6) ** 2)) * np.sin(2 * np.pi * 128e3 * t)

    out = sim._resample(burst((np.arange(n) - 0.5) * dt), dt)
    assert np.max(np.abs(out - burst(sim.time))) < 1e-9


def test_crop_gets_absorbing_layers_only_on_cut_sides() -> None:
    g = build_grid(_scenario(), spacing=1e-3, crop=CROP)
    lo_x, hi_x, lo_y, hi_y = g.absorbing
    assert hi_x == 0 and lo_x > 0 and lo_y > 0 and hi_y > 0
    m = material_arrays(_scenario(), g)
    assert m.damp.max() == 1.0 and m.damp.min() < 1.0
    assert np.all(m.damp[-3:, :][:, len(g.coords()[1]) // 2] == 1.0)  # free edge side


@pytest.fixture(scope="module")
def small_run() -> dict[str, object]:
    from fullwave.compare import _envelope, _peak, ray_traces

    s = _scenario()
    fw = FullWaveSimulator(s, spacing=1e-3, crop=CROP)
    fw.calibrate(distance=0.3)
    out = fw.run(0, 0)
    ray, _, _ = ray_traces(s, fw.n_time, ())
    t = fw.time
    win = (t > 100e-6) & (t < 170e-6)
    res = {}
    for r in range(2):
        res[f"fw{r}"] = _peak(_envelope(out.ascan[r]), t, win)
        res[f"ray{r}"] = _peak(_envelope(ray[r]), t, win)
    res["elapsed"] = out.elapsed
    return res


@pytest.mark.slow
def test_edge_echo_arrival_closed_form(small_run: dict[str, tuple[float, float]]) -> None:
    """Full-wave echo envelope peak vs the image-source closed form."""
    s = _scenario()
    c = s.material.shear_velocity
    half_burst = 0.5 * s.excitation.cycles / s.excitation.frequency
    for r, (xr, yr) in enumerate(s.transducer.receivers):
        t_closed = np.hypot(2 * L_EDGE - xr, yr) / c + half_burst
        t_fw = small_run[f"fw{r}"][0]
        assert abs(t_fw - t_closed) * 1e6 < DT_CLOSED_FORM_US, (r, t_fw, t_closed)


@pytest.mark.slow
def test_edge_echo_amplitude_vs_ray(small_run: dict[str, tuple[float, float]]) -> None:
    """Normal-incidence echo amplitude, both in reference units, within 1 dB."""
    for r in range(2):
        a_fw, a_ray = small_run[f"fw{r}"][1], small_run[f"ray{r}"][1]
        assert abs(20 * np.log10(a_fw / a_ray)) < DAMP_NORMAL_DB


@pytest.mark.slow
def test_edge_echo_arrival_vs_ray_target(small_run: dict[str, tuple[float, float]]) -> None:
    """Issue 7 target at normal incidence: |t_fw - t_ray| <= 0.5 us (measured +0.12 and
    +0.06 us). It holds since the ray model sums the PPM line forces pair by pair (near
    field) and the full-wave time step keeps the leapfrog's dispersion below 1e-4."""
    for r in range(2):
        dt = (small_run[f"fw{r}"][0] - small_run[f"ray{r}"][0]) * 1e6
        assert abs(dt) <= DT_TARGET_US
