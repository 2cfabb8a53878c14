"""The wall model's point fit (ogm.wall_model._fit_point, NumPy Levenberg-Marquardt)
against ``scipy.optimize.least_squares`` from the same start (the outside truth: SciPy's
trust-region solver, which the fit replaced so that mapping imports no SciPy)."""

from __future__ import annotations

import numpy as np
import pytest

from ogm.wall_model import _fit_point


def test_point_fit_is_scipys_least_squares() -> None:
    optimize = pytest.importorskip("scipy.optimize")
    rng = np.random.default_rng(0)
    for _ in range(200):
        n = int(rng.integers(2, 12))
        q = rng.uniform(-1, 2, 2)
        px, py = rng.uniform(0, 1.2, n), rng.uniform(0, 1, n)
        z = np.hypot(px - q[0], py - q[1]) + rng.normal(0, 2e-3, n)
        th = np.arctan2(q[1] - py, q[0] - px) + rng.normal(0, 0.1, n)
        q0 = np.array([np.mean(px + z * np.cos(th)), np.mean(py + z * np.sin(th))])

        def resid(v: np.ndarray, px=px, py=py, z=z) -> np.ndarray:  # type: ignore[no-untyped-def]
            return np.hypot(px - v[0], py - v[1]) - z

        want = optimize.least_squares(resid, q0)
        got, rms = _fit_point(px, py, z, th)
        assert np.hypot(*(got - want.x)) < 1e-6  # m; SciPy stops at 1e-8 relative
        assert rms == pytest.approx(float(np.sqrt(np.mean(want.fun**2))), rel=1e-4, abs=1e-9)
