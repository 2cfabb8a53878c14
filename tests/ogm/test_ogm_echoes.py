"""Echo extraction against closed-form image-source truth (tests/ogm/synth.py).

Truth: the perpendicular distance from the generator to each wall of an axis-aligned
rectangle, and the side it lies on; the A-scans hold bursts at the exact bistatic delays.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import synth

import ogm
from ogm.errors import MappingInputError

RECT = (0.0, 0.0, 1.2, 1.0)
RANGE_TOL = 0.5e-3  # m, the requirement on noise-free data


def _truth(pose, arr):
    """(forward distance, backward distance) to the walls along the beam (heading 0).

    Forward and backward echoes are *apart* by ``|2 zf - 2 zb| / c`` in time."""
    x, y, _ = pose
    if abs(arr) < 1e-9:
        return RECT[2] - x, x - RECT[0]
    return RECT[3] - y, y - RECT[1]


@pytest.fixture(scope="module")
def rect_data(tmp_path_factory):
    rng = np.random.default_rng(4)
    n = 24
    poses = np.column_stack([rng.uniform(0.15, 1.05, n), rng.uniform(0.15, 0.85, n), np.zeros(n)])
    path = synth.write_dataset(
        tmp_path_factory.mktemp("rect") / "rect.h5", poses, arrangements=(0.0, math.pi / 2)
    )
    ds = ogm.read_dataset(path)
    return ds, ogm.extract_echoes(ds)


def test_ranges_and_directions_on_noise_free_rectangle(rect_data):
    ds, e = rect_data
    checked = 0
    for ip, pose in enumerate(ds.pose):
        for ia, arr in enumerate(ds.arrangement):
            zf, zb = _truth(pose, arr)
            rows = (e.pose == ip) & (e.arrangement == ia)
            gap = abs(2 * zf - 2 * zb) / synth.C
            if gap <= synth.BURST:
                continue
            for d, z in ((1, zf), (-1, zb)):
                sel = rows & (e.direction == d)
                assert sel.sum() == 1, (ip, ia, d)
                # the correlation envelope of a burst lasts two burst lengths: closer
                # echoes overlap and pull each other's peaks (direction stays right)
                if gap > 2 * synth.BURST:
                    assert abs(e.range[sel][0] - z) < RANGE_TOL, (ip, ia, d, e.range[sel], z)
                    checked += 1
            # no echo reported on the wrong side
            assert rows.sum() == 2
    assert checked >= 40


def test_echo_columns_are_consistent(rect_data):
    ds, e = rect_data
    assert len(e) > 0
    head = ds.pose[e.pose, 2] + ds.arrangement[e.arrangement]
    expect = np.where(e.direction > 0, head, head + np.pi)
    np.testing.assert_allclose(np.cos(e.theta), np.cos(expect), atol=1e-12)
    np.testing.assert_allclose(e.x, ds.pose[e.pose, 0])
    # forward: R1 (larger x) first, backward: R2 first
    assert np.all((e.t2 - e.t1) * e.direction > 0)
    # amplitude relative to the reference: sqrt(2 / L) on axis (synth.py)
    # (echoes whose correlation envelopes do not overlap another echo's)
    zf, zb = np.array(
        [_truth(ds.pose[p], ds.arrangement[a]) for p, a in zip(e.pose, e.arrangement, strict=True)]
    ).T
    clear = np.abs(2 * zf - 2 * zb) / synth.C > 2 * synth.BURST
    length = 2 * e.range[clear]
    np.testing.assert_allclose(e.amplitude[clear], np.sqrt(2 / length), rtol=0.05)


def test_direct_normalisation_without_reference(tmp_path):
    """No reference A-scan: envelopes are normalised to the direct signal (0.3)."""
    poses = np.array([[0.4, 0.5, 0.0]])
    p = synth.write_dataset(tmp_path / "d.h5", poses, arrangements=(0.0,), with_reference=False)
    ds = ogm.read_dataset(p)
    e = ogm.extract_echoes(ds)
    assert sorted(e.direction.tolist()) == [-1, 1]
    fwd = e.amplitude[e.direction > 0][0]
    assert fwd == pytest.approx(math.sqrt(2 / (2 * 0.8)) / 0.3, rel=0.05)


def test_threshold_and_echo_count(tmp_path):
    poses = np.array([[0.4, 0.5, 0.0]])
    p = synth.write_dataset(tmp_path / "d.h5", poses, arrangements=(0.0,))
    ds = ogm.read_dataset(p)
    # forward echo at 0.8 m: amplitude sqrt(2/1.6) = 1.118 (+0.97 dB); backward 0.4 m: +3.98 dB
    e = ogm.extract_echoes(ds, ogm.MappingParams(threshold_db=2.0))
    assert e.direction.tolist() == [-1]
    e = ogm.extract_echoes(ds, ogm.MappingParams(threshold_db=6.0))
    assert len(e) == 0


def test_dead_zone_hides_near_echo(tmp_path):
    poses = np.array([[0.4, 0.5, 0.0]])
    p = synth.write_dataset(tmp_path / "d.h5", poses, arrangements=(0.0,), dead_zone=300e-6)
    e = ogm.extract_echoes(ogm.read_dataset(p))
    assert e.direction.tolist() == [1]  # the 0.4 m echo (250 us) is blanked


def test_params_from_scenario_mapping_table(tmp_path):
    toml = "id = 'x-v1'\n[mapping]\nechoes_per_direction = 1\nthreshold_db = -12.0\n"
    p = synth.write_dataset(tmp_path / "d.h5", np.array([[0.4, 0.5, 0.0]]), scenario_toml=toml)
    ds = ogm.read_dataset(p)
    prm = ogm.MappingParams.from_dataset(ds, z_max=2.0)
    assert (prm.echoes_per_direction, prm.threshold_db, prm.z_max) == (1, -12.0, 2.0)
    assert prm.resolution == 0.001
    with pytest.raises(MappingInputError, match="unknown mapping parameter"):
        ogm.MappingParams.from_dataset(ds, zmax=2.0)


@pytest.mark.parametrize(
    "kw", [{"beta": 2.0}, {"z_max": 0.0}, {"echoes_per_direction": 0}, {"band_low": 3e5}]
)
def test_bad_params_raise(kw):
    with pytest.raises(MappingInputError, match=next(iter(kw))):
        ogm.MappingParams(**kw)


def test_reference_level_is_the_reference_echo_envelope_peak(tmp_path):
    """The reference A-scan is one burst of amplitude 1, so its processed envelope peaks
    at the excitation's energy (the autocorrelation at lag 0; the band-pass passes the
    128 kHz burst almost unchanged)."""
    from ogm import echoes

    ds = ogm.read_dataset(synth.write_dataset(tmp_path / "r.h5", np.array([[0.4, 0.5, 0.0]])))
    level = echoes.reference_level(ds, ogm.MappingParams())
    assert level == pytest.approx(float(np.sum(synth.excitation() ** 2)), rel=0.02)
    assert echoes.reference_level(ds, ogm.MappingParams(normalise_to="direct")) is None
    given = ogm.MappingParams(normalise_to="value", reference_value=2.5)
    assert echoes.reference_level(ds, given) == 2.5
    assert "reference_level" in echoes.__all__


def test_reference_level_without_reference(tmp_path):
    from ogm import echoes

    poses = np.array([[0.4, 0.5, 0.0]])
    p = synth.write_dataset(tmp_path / "n.h5", poses, with_reference=False)
    ds = ogm.read_dataset(p)
    assert echoes.reference_level(ds, ogm.MappingParams()) is None  # auto: direct signal
    with pytest.raises(MappingInputError, match="no 'reference'"):
        echoes.reference_level(ds, ogm.MappingParams(normalise_to="reference"))


def test_world_columns_follow_pose_and_generator_offset(tmp_path):
    """x, y: the generator's world position (pose + R(heading + arrangement) offset);
    theta: the beam's world direction, + pi backward, wrapped to (-pi, pi]. Shifting the
    generator and both receivers by the same sensor-frame vector moves x, y only."""
    import h5py

    poses = np.array([[0.4, 0.5, 3.0], [0.7, 0.4, -3.1], [0.6, 0.5, 1.6]])
    arrs = (0.0, math.pi / 2)
    path = synth.write_dataset(tmp_path / "h.h5", poses, arrangements=arrs)
    plain = ogm.extract_echoes(ogm.read_dataset(path))
    g = np.array([0.01, -0.02])
    with h5py.File(path, "r+") as f:
        f["generator_offset"][...] = g
        f["receiver_offset"][...] = f["receiver_offset"][()] + g
    e = ogm.extract_echoes(ogm.read_dataset(path))
    assert len(e) >= 6 and {-1, 1} <= set(e.direction.tolist())
    for k in ("pose", "arrangement", "direction", "range", "t1", "t2", "amplitude"):
        np.testing.assert_array_equal(getattr(e, k), getattr(plain, k), err_msg=k)
    for i in range(len(e)):
        pose, arr = poses[e.pose[i]], arrs[e.arrangement[i]]
        np.testing.assert_allclose((e.x[i], e.y[i]), synth.sensor_world(pose, arr, g), atol=1e-12)
        w = math.remainder(pose[2] + arr + (0.0 if e.direction[i] > 0 else math.pi), 2 * math.pi)
        assert e.theta[i] == (math.pi if w == -math.pi else w)
    assert np.all((e.theta > -math.pi) & (e.theta <= math.pi))
    assert np.ptp(e.x - plain.x) > 0.005  # the offset did move the generator
