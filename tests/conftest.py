import gymnasium as gym
import pytest

import uc_evt_bench  # noqa: F401  (registers the envs)


@pytest.fixture
def make_env():
    """gymnasium.make that closes every env it made at the end of the test."""
    made = []

    def _make(env_id="UCEVT-FlexibleRoom-v0", **kwargs):
        env = gym.make(env_id, **kwargs)
        made.append(env)
        return env

    yield _make
    for env in made:
        env.close()
