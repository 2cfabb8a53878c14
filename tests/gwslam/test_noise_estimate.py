"""The odometry and range noise are estimated from the residuals (gwslam.variance).

The truth is constructed here: a robot drives three times round a 0.7 x 0.4 m loop in a
1.2 x 1.0 m rectangle plate (tests/gwslam/conftest.py), its odometry steps are the true
ones with white noise of KNOWN std added in the model's own terms (gtsam's Pose2
local coordinates, std ``t sqrt(d)`` per body-frame coordinate and ``h sqrt(d)`` in
heading), and its echoes of the four edges are the exact ranges
(:func:`gwslam.model.predict_range` at the true pose) plus white noise of known std. The
estimator starts from the SlamParams defaults (2 mm/sqrt(m), 1 deg/sqrt(m), 2 mm) and
sees only the believed poses and the ranges.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from tests.gwslam.conftest import believed_loop

gtsam = pytest.importorskip("gtsam")

import gwslam  # noqa: E402
import ogm  # noqa: E402
from gwslam.gtsam_backend import Observations  # noqa: E402
from gwslam.model import SensorGeometry, predict_range  # noqa: E402
from gwslam.pipeline import estimate_noise  # noqa: E402
from gwslam.variance import huber_beta  # noqa: E402

#: The lab head (scenarios/builtin/paper-lab-plate-v1.toml): 0 and 90 degree arrangements.
GEO = SensorGeometry(
    np.radians([0.0, 90.0]), np.zeros(2), np.array([[0.025, 0.04], [-0.025, 0.04]])
)
#: The plate's edges as (phi, rho), each seen by (arrangement, direction).
WALLS = {(0, 1): (0.0, 1.2), (0, -1): (math.pi, 0.0), (1, 1): (math.pi / 2, 1.0),
         (1, -1): (-math.pi / 2, 0.0)}  # fmt: skip


def _problem(t: float, h_deg: float, sigma_r: float, seed: int):  # type: ignore[no-untyped-def]
    one = believed_loop()
    true = np.vstack([one] + [one[1:]] * 2)  # three laps, 133 poses
    rng = np.random.default_rng(seed)
    believed = [gtsam.Pose2(*true[0])]
    for a, b in zip(true[:-1], true[1:], strict=True):
        actual = gtsam.Pose2(*a).between(gtsam.Pose2(*b))
        d = math.hypot(actual.x(), actual.y())
        nu = rng.normal(0.0, 1.0, 3) * math.sqrt(d) * np.array([t, t, math.radians(h_deg)])
        # the factor's error is Logmap(reported^-1 actual): make it nu
        believed.append(believed[-1].compose(actual.compose(gtsam.Pose2.Expmap(nu).inverse())))
    bel = np.array([[q.x(), q.y(), q.theta()] for q in believed])
    keys = sorted(WALLS)
    pose = np.repeat(np.arange(len(true)), len(keys))
    arr = np.tile([k[0] for k in keys], len(true))
    dirn = np.tile([k[1] for k in keys], len(true))
    wall = np.tile(np.arange(len(keys)), len(true))
    lines = np.array([WALLS[k] for k in keys])
    z = np.array([predict_range(true[i], lines[w], GEO, a, d)
                  for i, a, d, w in zip(pose, arr, dirn, wall, strict=True)])  # fmt: skip
    z = z + rng.normal(0.0, sigma_r, z.size)
    obs = Observations(pose=pose, arrangement=arr, direction=dirn.astype(np.int64), range=z,
                       wall=wall)  # fmt: skip
    start = lines + np.array([0.01, 0.003])  # the wall mapper's fit is not exact
    return bel, start, obs


def test_huber_beta_is_the_expectation_of_the_clipped_square() -> None:
    """Closed form against its definition by quadrature of the normal density (d=1)."""
    e = np.linspace(-12, 12, 240001)
    pdf = np.exp(-(e**2) / 2) / math.sqrt(2 * math.pi)
    quad = np.trapezoid(np.minimum(np.abs(e), 2.0) ** 2 * pdf, e)
    assert huber_beta(2.0, 1) == pytest.approx(quad, abs=1e-6)
    assert huber_beta(math.inf, 3) == 1.0
    assert huber_beta(50.0, 3) == pytest.approx(1.0, abs=1e-9)


def test_known_noise_is_recovered() -> None:
    """Odometry 4 mm/sqrt(m) and 2 deg/sqrt(m), ranges 1 mm. Stated tolerance: 10 % on
    the range std (532 rows, nearly all redundant), 25 % on the translation walk (its
    redundancy is about a third of its 264 rows), a factor 2 on the heading walk (a
    heading step of 0.45 deg shows in the ranges only through 0.35 mm/deg and in the
    positions through 0.4 mm over a step: its redundancy is a few rows of 132)."""
    bel, lines, obs = _problem(0.004, 2.0, 0.001, 1)
    sp = gwslam.SlamParams(noise_rounds=12)
    got = estimate_noise(bel, bel, lines, obs, GEO, sp)
    assert got.range_sigma == pytest.approx(0.001, rel=0.10)
    assert got.odometry_translation == pytest.approx(0.004, rel=0.25)
    assert 1.0 < got.odometry_heading_deg < 4.0


def test_zero_odometry_noise_goes_to_the_floors() -> None:
    """Exact odometry: the translation and heading walks fall to (near) their floors,
    from the defaults 200 and 100 times above them; the range std stays right."""
    bel, lines, obs = _problem(0.0, 0.0, 0.001, 3)
    sp = gwslam.SlamParams(noise_rounds=40)
    got = estimate_noise(bel, bel, lines, obs, GEO, sp)
    assert got.odometry_heading_deg == sp.heading_bounds_deg[0]
    assert got.odometry_translation < 10 * sp.translation_bounds[0]
    assert got.range_sigma == pytest.approx(0.001, rel=0.10)


def test_fixed_noise_is_used_as_given(biased_loop: Path) -> None:
    """``noise="fixed"`` keeps the levels given; the
    default estimates them (the noise-free loop's odometry is exact, so its walks fall
    well below the defaults)."""
    ds = ogm.read_dataset(biased_loop)
    sp = gwslam.SlamParams(noise="fixed", range_sigma=0.003, odometry_heading_deg=0.5)
    res = gwslam.slam(ds, slam_params=sp)
    assert (res.range_sigma, res.odometry_heading_deg) == (0.003, 0.5)
    assert res.odometry_translation == sp.odometry_translation
    est = gwslam.slam(ds, slam_params=dataclasses.replace(sp, noise="estimated"))
    assert est.odometry_heading_deg < 0.5 * sp.odometry_heading_deg
    assert est.range_sigma < sp.range_sigma


def test_noise_parameters_are_checked() -> None:
    with pytest.raises(gwslam.SlamInputError, match="'noise'"):
        gwslam.SlamParams(noise="guessed")
    with pytest.raises(gwslam.SlamInputError, match="heading_bounds_deg"):
        gwslam.SlamParams(heading_bounds_deg=(1.0, 0.1))
    assert dataclasses.replace(gwslam.SlamParams(), noise="fixed").noise == "fixed"


def test_the_dense_information_inverts_to_gtsams_marginals() -> None:
    """``gwslam.variance.information`` (what the redundancies and eval.slam_rotation's
    rotation std are computed from), inverted, gives gtsam's own
    ``Marginals.marginalCovariance`` of a pose (gtsam's sparse elimination)."""
    from gtsam.symbol_shorthand import X

    from gwslam.gtsam_backend import solve
    from gwslam.variance import information

    bel, lines, obs = _problem(0.004, 2.0, 0.001, 4)
    sol = solve(bel, bel, lines, obs, GEO, gwslam.SlamParams())
    info, off = information(sol.graph, sol.values, sol.dims)
    cov = np.linalg.inv(info)
    marg = gtsam.Marginals(sol.graph, sol.values)
    for i in (0, 40, 100):
        o = off[int(X(i))]
        want = np.asarray(marg.marginalCovariance(X(i)))
        np.testing.assert_allclose(cov[o : o + 3, o : o + 3], want, rtol=1e-6, atol=1e-14)


@pytest.mark.parametrize("arrangement", [0, 1])
@pytest.mark.parametrize("direction", [1, -1])
def test_range_jacobians_match_finite_differences(arrangement: int, direction: int) -> None:
    """The analytic derivatives of the range against central differences of
    :func:`gwslam.model.predict_range` (the pose stepped by gtsam's own retraction), at
    oblique poses and walls."""
    from gwslam.model import range_jacobians

    rng = np.random.default_rng(arrangement * 2 + (direction > 0))
    eps = 1e-6
    for _ in range(5):
        pose = np.array([rng.uniform(0.3, 0.9), rng.uniform(0.3, 0.7), rng.uniform(-0.3, 0.3)])
        line = np.array([rng.uniform(-0.3, 0.3) + arrangement * math.pi / 2, 1.3])
        if direction < 0:
            line = np.array([line[0] + math.pi, -0.2])
        z, hp, hl = range_jacobians(pose, line, GEO, arrangement, direction)
        assert z == predict_range(pose, line, GEO, arrangement, direction)
        base = gtsam.Pose2(*pose)
        for k in range(3):
            dv = np.zeros(3)
            dv[k] = eps
            a, b = base.retract(dv), base.retract(-dv)
            za = predict_range(
                np.array([a.x(), a.y(), a.theta()]), line, GEO, arrangement, direction
            )
            zb = predict_range(
                np.array([b.x(), b.y(), b.theta()]), line, GEO, arrangement, direction
            )
            num = (za - zb) / (2 * eps)
            assert hp[0, k] == pytest.approx(num, abs=1e-7)
        for k in range(2):
            dl = np.zeros(2)
            dl[k] = eps
            num = (
                predict_range(pose, line + dl, GEO, arrangement, direction)
                - predict_range(pose, line - dl, GEO, arrangement, direction)
            ) / (2 * eps)
            assert hl[0, k] == pytest.approx(num, abs=1e-7)
