"""The Gymnasium environments: the API checker, and seeding.

Outside truth: ``gymnasium.utils.env_checker.check_env`` (Gymnasium's own checks of the
spaces, reset/step signatures, seeding and determinism)."""

from __future__ import annotations

import numpy as np
import pytest
from explore_cases import small

gym = pytest.importorskip("gymnasium")

from explore import SessionParams  # noqa: E402
from explore.env import ENV_IDS, PlateMappingEnv  # noqa: E402

SESSION = SessionParams(reach=0.5, plan_resolution=0.02)


def _env(action: str) -> PlateMappingEnv:
    return PlateMappingEnv(small(), action=action, max_poses=6, session=SESSION, downsample=2)


@pytest.mark.parametrize("action", ["discrete", "waypoint"])
def test_check_env_passes(action: str) -> None:
    from gymnasium.utils.env_checker import check_env

    check_env(_env(action), skip_render_check=True)


def _episode(env: PlateMappingEnv, seed: int, actions: list) -> list:
    obs, info = env.reset(seed=seed)
    out = [(obs["map"].copy(), obs["pose"].copy(), 0.0)]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs["map"].copy(), obs["pose"].copy(), r))
        if term or trunc:
            break
    return out


def test_same_seed_gives_the_same_trajectory() -> None:
    env = _env("discrete")
    actions = [0, 2, 0, 3, 1]
    a, b = _episode(env, 7, actions), _episode(env, 7, actions)
    assert len(a) == len(b) == 6
    for (m1, p1, r1), (m2, p2, r2) in zip(a, b, strict=True):
        assert np.array_equal(m1, m2) and np.array_equal(p1, p2) and r1 == r2
    # rewards are newly covered area: the first moves uncover plate
    assert sum(r for _, _, r in a) > 0
    assert env._session is not None
    first = env._session.measurements[0].ascan.copy()
    env.reset(seed=8)  # another seed: other noise in the A-scans
    assert env._session is not None
    assert not np.array_equal(first, env._session.measurements[0].ascan)


def test_ids_are_registered_and_a_crash_ends_the_episode() -> None:
    for env_id in ENV_IDS:
        assert env_id in gym.registry
    env = PlateMappingEnv(small(), action="waypoint", max_poses=20, session=SESSION,
                          max_move=0.05)  # fmt: skip
    env.reset(seed=0)
    # drive left (the plate's edge is 15 cm away, the footprint 5.7 cm): a crash
    for _ in range(5):
        _, r, term, _, info = env.step(np.array([-1.0, 0.0], dtype=np.float32))
        if term:
            break
    assert term and info["crashed"] and r == env.crash_reward
