import signal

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


@pytest.fixture
def python_sigint():
    """Python's own Ctrl-C handler (``KeyboardInterrupt``) for the test, whatever this process inherited: a job a
    script starts in the background inherits SIGINT ignored, and under it a Ctrl-C raises nothing."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)
