"""Tests that walk the registry: every registered id behaves as a gymnasium env should."""

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

from uc_evt_bench.registry import SCENES, env_ids

IDS = env_ids()


def test_registry_table_tags_every_row_and_has_the_training_scene():
    assert "UCEVT-FlexibleRoom-v0" in env_ids("train")
    assert all(row.split in ("train", "unseen") for row in SCENES)
    assert set(env_ids("train")) | set(env_ids("unseen")) == set(IDS)
    # the board's order, which the tables and compare take from here: the training scene, then the unseen by name
    assert IDS == ["UCEVT-FlexibleRoom-v0"] + sorted(env_ids("unseen")) and IDS[1] == "UCEVT-BrassGardens-v0"
    assert gym.spec("UCEVT-FlexibleRoom-v0").max_episode_steps is None  # the env keeps its own horizon


def test_namespaced_make_imports_the_package():
    env = gym.make("uc_evt_bench:UCEVT-FlexibleRoom-v0")
    assert env.spec.id == "UCEVT-FlexibleRoom-v0"
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_with_warnings_as_errors(env_id, make_env):
    env = make_env(env_id, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=False)


def _rollout(env, seed, steps=40):
    obs, info = env.reset(seed=seed)
    trace = [(obs, info)]
    env.action_space.seed(seed)
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        trace.append((obs, r, term, trunc, info))
        if term or trunc:
            break
    return trace


@pytest.mark.parametrize("env_id", IDS)
def test_one_seed_one_trajectory(env_id, make_env):
    a, b = make_env(env_id, rgb=True), make_env(env_id, rgb=True)
    ta, tb = _rollout(a, 7), _rollout(b, 7)
    assert data_equivalence(ta, tb)
    assert not data_equivalence(ta, _rollout(a, 8))


@pytest.mark.parametrize("env_id", IDS)
def test_observations_in_space_finite_and_not_shared(env_id, make_env):
    env = make_env(env_id, rgb=True, depth=True)
    trace = _rollout(env, 3, steps=15)
    masks = []
    for item in trace:
        obs = item[0]
        assert env.observation_space.contains(obs)
        assert np.all(np.isfinite(obs["depth"]))
        masks.append(obs["mask"])
    for first, second in zip(masks, masks[1:]):
        assert not np.shares_memory(first, second)
    masks[0][:] = 7  # writing into an old observation must not change the env
    assert not np.all(env.unwrapped._observe(False, None, *env.unwrapped._look())[0]["mask"] == 7)


@pytest.mark.parametrize("env_id", IDS)
def test_pickled_env_reproduces_the_original(env_id, make_env):
    env = make_env(env_id).unwrapped
    clone = pickle.loads(pickle.dumps(env))
    try:
        assert data_equivalence(env.reset(seed=5), clone.reset(seed=5))
        action = np.array([0.4, -0.3], np.float32)
        assert data_equivalence(env.step(action), clone.step(action))
    finally:
        clone.close()
