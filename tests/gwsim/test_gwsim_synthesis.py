"""A-scan synthesis checked against closed-form image-source geometry and 2D spreading."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import correlate, hilbert
from simcases import rectangle

from gwsim.simulate import PoseSimulator

C_T = 3200.0


def _envelope_peak_time(
    signal: np.ndarray, excitation: np.ndarray, fs: float, t_lo: float, t_hi: float
) -> tuple[float, float]:
    """Arrival time (s) and height of the matched-filter envelope peak in [t_lo, t_hi],
    refined by a parabola through the three samples around the maximum."""
    xc = correlate(signal, excitation, mode="full")[len(excitation) - 1 :]
    env = np.abs(hilbert(xc))
    i0, i1 = int(t_lo * fs), int(t_hi * fs)
    i = i0 + int(np.argmax(env[i0:i1]))
    a, b, c = env[i - 1], env[i], env[i + 1]
    delta = 0.5 * (a - c) / (a - 2 * b + c)
    return (i + delta) / fs, b - 0.25 * (a - c) * delta


def _image_lengths(src: np.ndarray, rx: np.ndarray) -> dict[str, float]:
    """First-order image-source path lengths in the 2 x 1 m rectangle (closed form:
    the image of (x, y) in x = 0 is (-x, y), in x = 2 is (4 - x, y), ...)."""
    x, y = src
    images = {"x=0": (-x, y), "x=2": (4 - x, y), "y=0": (x, -y), "y=1": (x, 2 - y)}
    return {k: float(np.hypot(rx[0] - ix, rx[1] - iy)) for k, (ix, iy) in images.items()}


def _exact_wall_echo(
    src: np.ndarray, rx: np.ndarray, wall_x: float, sim: PoseSimulator, n_ap: int = 15
) -> np.ndarray:
    """Outside truth for a wall x = wall_x normal to the transducer axis (+x): the image
    of every sampled point of the 12 transverse line forces (n_ap points across each 30 mm
    line) coupled to every point of the receiver by the exact 2D line-source Green's
    function ``H0^(2)(k r)`` (scipy), polarisation ``(dx/r)^2``, read as velocity
    (``i omega`` x displacement); brute force, independent of gwsim.transducer."""
    from scipy.special import hankel2

    syn = sim.synth
    t = sim.scenario.transducer
    xm = (np.arange(12) - 5.5) * t.wavelength / 2
    ys = (np.arange(n_ap) + 0.5) / n_ap * t.aperture - t.aperture / 2
    sx, sy = np.meshgrid(xm, ys, indexing="ij")
    sgn = np.repeat(((-1.0) ** np.arange(12))[:, None], n_ap, axis=1).ravel()
    ps = np.column_stack([2 * wall_x - (src[0] + sx.ravel()), src[1] + sy.ravel()])
    pr = np.column_stack([rx[0] + sx.ravel(), rx[1] + sy.ravel()])
    dx = pr[:, None, 0] - ps[None, :, 0]
    dy = pr[:, None, 1] - ps[None, :, 1]
    r = np.hypot(dx, dy)
    w = sgn[:, None] * sgn[None, :] * (dx / r) ** 2
    k = 2 * np.pi * syn.freqs / C_T
    h = np.array([np.sum(w * hankel2(0, kk * r)) for kk in k]) * 1j * syn.omega
    full = np.zeros(syn.nfft // 2 + 1, dtype=complex)
    full[syn.bins] = syn.spectrum * h
    return np.fft.irfft(full, syn.nfft)[: syn.n_time]


def test_first_order_times_match_image_sources() -> None:
    """Truth-table times are the closed-form image distances (1e-7 s); the envelope
    peaks of the two on-axis walls (0.5 m behind and 1.5 m ahead) agree within 0.05 us
    with the exact 2D Green's-function sum over both footprints (near field of the
    15 cm PPM array: up to 0.55 us before the image distance / c_T here)."""
    s = rectangle(att=0.0)
    sim = PoseSimulator(s)
    angle, paths = sim.trace(0, 0)
    src = sim.poses[0, :2] + sim.generator
    for r, rx_off in enumerate(sim.receivers):
        rx = sim.poses[0, :2] + rx_off
        expect = _image_lengths(src, rx)
        first = [p for p in paths[r] if p.kind == "reflection" and p.order == 1]
        got = sorted(p.length / C_T for p in first)
        assert got == pytest.approx(sorted(v / C_T for v in expect.values()), abs=1e-7)
        for wall, wall_x in (("x=0", 0.0), ("x=2", 2.0)):
            one = [p for p in first if abs(p.length - expect[wall]) < 1e-9]
            clean, _rows = sim.synth.ascan(one, angle)
            exact = _exact_wall_echo(src, rx, wall_x, sim)
            t_true = expect[wall] / C_T
            lo, hi = t_true - 40e-6, t_true + 40e-6
            fs, exc = sim.synth.fs, sim.synth.excitation
            t_peak, _ = _envelope_peak_time(clean, exc, fs, lo, hi)
            t_exact, _ = _envelope_peak_time(exact, exc, fs, lo, hi)
            assert abs(t_peak - t_exact) < 0.05e-6, (wall, r, t_peak, t_exact)
            assert abs(t_peak - t_true) < 0.6e-6


def test_far_near_amplitude_follows_inverse_sqrt_length() -> None:
    """Monostatic receiver on the generator, both walls on the beam axis (phi = 0 and pi,
    where the bidirectional pattern is equal): the echo ratio is sqrt(L_near / L_far),
    the 2D cylindrical spreading law, with attenuation switched off."""
    s = rectangle(att=0.0, receivers="[[0.0, 0.0]]", path="[[0.6, 0.5]]")
    sim = PoseSimulator(s)
    angle, paths = sim.trace(0, 0)
    clean, _ = sim.synth.ascan(paths[0], angle)
    l_near, l_far = 2 * 0.6, 2 * 1.4
    fs = sim.synth.fs
    _, a_near = _envelope_peak_time(
        clean, sim.synth.excitation, fs, l_near / C_T - 30e-6, l_near / C_T + 30e-6
    )
    _, a_far = _envelope_peak_time(
        clean, sim.synth.excitation, fs, l_far / C_T - 30e-6, l_far / C_T + 30e-6
    )
    assert a_far / a_near == pytest.approx(np.sqrt(l_near / l_far), rel=0.01)


def test_attenuation_is_db_per_metre() -> None:
    """With 3 dB/m the 2.8 m echo loses 3 * (2.8 - 1.2) dB more than the 1.2 m one."""
    amps = []
    for att in (0.0, 3.0):
        s = rectangle(att=att, receivers="[[0.0, 0.0]]", path="[[0.6, 0.5]]")
        sim = PoseSimulator(s)
        angle, paths = sim.trace(0, 0)
        _, rows = sim.synth.ascan(paths[0], angle)
        by_len = {round(p.length, 6): a for _m, p, _t, a in rows if p.kind == "reflection"}
        amps.append(by_len[2.8] / by_len[1.2])
    assert 20 * np.log10(amps[1] / amps[0]) == pytest.approx(-3.0 * 1.6, abs=1e-9)


def test_reference_echo_peaks_at_one() -> None:
    """The stored reference A-scan is the unit of amplitude (docs/design.md, "Amplitude
    unit"), and a real
    monostatic wall at 1 m on axis reproduces it (same physics, independent path)."""
    s = rectangle(att=0.5, receivers="[[0.0, 0.0]]", path="[[1.0, 0.5]]", duration=1.0e-3)
    sim = PoseSimulator(s)
    assert np.max(np.abs(sim.synth.reference)) == pytest.approx(1.0, abs=1e-12)
    angle, paths = sim.trace(0, 0)
    # keep only the two on-axis walls (x = 0 and x = 2, both 1 m away)
    on_axis = [
        p
        for p in paths[0]
        if p.kind == "reflection"
        and p.order == 1
        and abs(p.length - 2.0) < 1e-9
        and abs(np.sin(p.departure)) < 1e-9
    ]
    assert len(on_axis) == 2
    one, _ = sim.synth.ascan(on_axis[:1], angle)
    assert np.max(np.abs(one)) == pytest.approx(1.0, rel=1e-6)


def test_sh1_is_dispersed_and_slower() -> None:
    """SH1 at 205 kHz (phase-matched to the 25 mm PPM) travels at the closed-form group
    velocity c_T sqrt(1 - (f_c/f)^2), f_c = c_T / 2d = 160 kHz, and its echo is longer
    than the SH0 one (dispersion)."""
    from dataclasses import replace

    s = rectangle(att=0.0, receivers="[[0.0, 0.0]]", path="[[0.6, 0.5]]", duration=2.0e-3)
    s1 = replace(
        s,
        excitation=replace(s.excitation, frequency=205e3),
        acquisition=replace(s.acquisition, modes=("SH1",)),
    )
    sim = PoseSimulator(s1)
    angle, paths = sim.trace(0, 0)
    clean, _ = sim.synth.ascan(paths[0], angle)
    cg = C_T * np.sqrt(1 - (160e3 / 205e3) ** 2)
    t_true = 1.2 / cg
    t_peak, _ = _envelope_peak_time(
        clean, sim.synth.excitation, sim.synth.fs, t_true - 80e-6, t_true + 80e-6
    )
    # the group delay of the dispersed packet at its spectral centroid, not exactly f0
    assert t_peak == pytest.approx(t_true, rel=0.03)
    assert sim.synth.modes[0].c_group == pytest.approx(cg, rel=1e-12)


@pytest.mark.parametrize(
    "scenario_id", ["paper-fea-plate-v1", "paper-lab-plate-v1", "tank-floor-v1"]
)
def test_compiled_sum_equals_numpy_reference(scenario_id: str) -> None:
    """The numba kernel at every bin (Synthesizer.transfer_sum, ``pair_sum="exact"``)
    reproduces the readable NumPy form (Synthesizer.path_transfer summed over paths) with
    reflections, weld crossings and reflections, and diffraction, to 1e-11 of the largest
    bin of the summed magnitudes (rounding scales with what is added, not with what is
    left after cancellation; the SH0 kernel advances its phases by complex rotations,
    which round at ~1e-13). The default synthesis on frequency nodes is checked against
    this one in tests/gwsim/test_node_synthesis.py."""
    import scenarios
    from gwsim.synthesis import Synthesizer

    s = scenarios.load(scenario_id)
    sim = PoseSimulator(s)
    exact = Synthesizer(sim.synth.scenario, pair_sum="exact")
    for pose in (0, len(sim.poses) // 2, len(sim.poses) - 1):
        for a in range(len(sim.arrangements)):
            angle, paths = sim.trace(pose, a)
            for mode in exact.modes:
                ref = exact.path_transfer(mode, paths[0], angle)
                total, at_f0 = exact.transfer_sum(mode, paths[0], angle)
                scale = max(np.abs(ref).sum(axis=0).max(), 1e-300)
                assert np.max(np.abs(total - ref.sum(axis=0))) <= 1e-11 * scale
                assert np.max(np.abs(at_f0 - ref[:, exact.f0_bin])) <= 1e-11 * scale


def test_cached_weld_coefficients_match_direct_model() -> None:
    """The synthesis's weld coefficients agree with direct oblique mode matching
    (gwsim.weld_modes) at the synthesis bins and random angles. The plate-velocity weld
    (the cached normal-incidence table at the reduced frequency): every bin within 4e-3
    (the table's tolerance 1e-3 and its linear interpolation). A weld metal with its own
    velocity (angle grid of WELD_ANGLE_STEP, linear in angle): 99 % of the bins within
    0.03; the trapped-SH1 resonance, 0.2 kHz wide, moves with the angle, so the few bins
    at it are not bounded by more than |R| <= 1."""
    import dataclasses

    import scenarios
    from gwsim.synthesis import WELD_LAYERS, WELD_MODES
    from gwsim.weld_modes import mode_matching, weld_cross_section

    s = scenarios.load("paper-lab-plate-v1")
    slow_weld = dataclasses.replace(s.welds[0], metal_shear_velocity=3150.0)
    slow = dataclasses.replace(s, welds=(slow_weld,))
    for scen, n_angles in ((s, 12), (slow, 3)):
        sim = PoseSimulator(scen)
        mode = sim.synth.modes[0]
        weld_id = next(iter(sim.synth._weld_index))
        section = weld_cross_section(
            scen.welds[0], thickness=0.01, c_t=3200.0, density=7850.0, n_layers=WELD_LAYERS
        )
        errs = []
        for theta in np.random.default_rng(3).uniform(0.0, 1.4, n_angles):
            res = mode_matching(
                section,
                omega=sim.synth.omega,
                thickness=0.01,
                c_t=3200.0,
                density=7850.0,
                n_modes=WELD_MODES,
                theta=theta,
                incident=[0],
            )
            errs.append(np.abs(sim.synth._weld(mode, weld_id, theta, True) - res.R[:, 0, 0]))
            errs.append(np.abs(sim.synth._weld(mode, weld_id, theta, False) - res.T[:, 0, 0]))
        e = np.concatenate(errs)
        if scen is s:
            assert np.max(e) < 4e-3
        else:
            assert np.quantile(e, 0.99) < 0.03


def test_weld_of_its_own_velocity_reflects_totally_at_grazing() -> None:
    """Near grazing incidence a weld of a slower metal reflects almost everything: the
    synthesis's angle grid must not drop to R = 0 there (its last node once sat where
    sin^2 rounds to 1 and the incident mode counted as cut off). Truth: energy
    conservation, |R|^2 + |T|^2 = 1 for SH0 below the SH1 cut-off (lossless, one
    propagating mode), and |R| -> 1 as the trace wavenumber passes the weld metal's."""
    import dataclasses

    import scenarios

    s = scenarios.load("paper-lab-plate-v1")
    slow = dataclasses.replace(
        s, welds=(dataclasses.replace(s.welds[0], metal_shear_velocity=3000.0),)
    )
    sim = PoseSimulator(slow)
    mode = sim.synth.modes[0]
    weld_id = next(iter(sim.synth._weld_index))
    band = (sim.synth.freqs > 100e3) & (sim.synth.freqs < 150e3)
    for deg in (89.6, 89.95, 90.0):
        th = np.deg2rad(deg)
        r = sim.synth._weld(mode, weld_id, th, True)[band]
        t = sim.synth._weld(mode, weld_id, th, False)[band]
        assert np.all(np.abs(r) > 0.99), (deg, np.abs(r).min())
        np.testing.assert_allclose(np.abs(r) ** 2 + np.abs(t) ** 2, 1.0, atol=2e-3)


def test_reference_is_whole_for_short_records() -> None:
    """The reference echo (2 m of path, 625 us for SH0) is synthesised on its own length,
    so a 0.3 ms record has the same amplitude unit as a 2 ms one."""
    short = PoseSimulator(rectangle(duration=0.3e-3, path="[[0.3, 0.5]]"))
    long = PoseSimulator(rectangle(duration=2.0e-3, path="[[0.3, 0.5]]"))
    assert short.synth.reference.size >= 2.0 / C_T * short.synth.fs
    assert np.max(np.abs(short.synth.reference)) == pytest.approx(1.0, abs=1e-12)
    # different FFT lengths sample the spectrum on different bins: agreement to 1e-5
    assert short.synth.scale == pytest.approx(long.synth.scale, rel=1e-5)
    a_s, p_s = short.trace(0, 0)
    a_l, p_l = long.trace(0, 0)
    sig_s, _ = short.synth.ascan(p_s[0], a_s)
    sig_l, _ = long.synth.ascan(p_l[0], a_l)
    n = sig_s.size - 400  # away from the FFT padding at the end of the short record
    # the two FFT lengths keep slightly different bins at the band edges (below
    # BAND_LEVEL_DB = -60 dB per bin), so the records agree to 1e-4 of the reference
    assert np.allclose(sig_s[:n], sig_l[:n], atol=1e-4)


def test_sensor_positions_are_the_frames_transform() -> None:
    """PoseSimulator.sensors places the generator and receivers where
    gwcore.frames.sensor_to_world does (to the last bit of the sum's order, 2.2e-16 m)
    and reports the beam angle heading + arrangement, at turned poses of a real scan."""
    import scenarios
    from gwcore.frames import sensor_to_world

    s = scenarios.load("paper-lab-plate-v2")
    sim = PoseSimulator(s)
    last_pose, last_arr = len(sim.poses) - 1, len(sim.arrangements) - 1
    for i, a in ((0, 0), (last_pose // 2, last_arr), (last_pose, last_arr)):
        angle, gen, rxs = sim.sensors(i, a)
        pose, arr = sim.poses[i : i + 1], sim.arrangements[a : a + 1]
        assert angle == sim.poses[i, 2] + sim.arrangements[a]
        want = [sensor_to_world(pose, arr, o)[0, 0] for o in (sim.generator, *sim.receivers)]
        np.testing.assert_allclose(np.vstack([gen, rxs]), want, rtol=0, atol=1e-15)


def test_sh1_weld_reflection_stays_total_towards_grazing() -> None:
    """SH1 on a plate-velocity weld (the normal-incidence table at the reduced
    frequency): as incidence nears grazing the parent plate's k_x tends to 0, so its
    impedance does and any bead reflects totally (the k_x -> 0 limit of a thickness
    step's R = (Z0 - Z1)/(Z0 + Z1) -> -1). The table must not fade to 0 there (its node
    at the SH1 cut-off holds 0)."""
    import warnings

    import scenarios

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = scenarios.load(
            "paper-weld-sweep-v1", {"acquisition.modes": ["SH1"], "excitation.frequency": 204.9e3}
        )
    sim = PoseSimulator(s)
    mode = sim.synth.modes[0]
    weld_id = next(iter(sim.synth._weld_index))
    live = mode.gain > 0
    for deg in (89.5, 89.9, 89.99, 90.0):
        r = sim.synth._weld(mode, weld_id, np.deg2rad(deg), True)[live]
        assert np.all(np.abs(r) > 0.99), (deg, np.abs(r).min())
