"""scripts/mirror_policy.py, session 43's test-time mirror of ``hievt``'s policy (not shipped), on real masks."""

import importlib.util
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from room_masks import flexible_room_masks
from uc_evt_bench.hievt.agap.policy import load_control_policy
from uc_evt_bench.hievt.agent import DEFAULT_WEIGHTS

_SPEC = importlib.util.spec_from_file_location("mirror_policy",
                                               Path(__file__).parents[1] / "scripts" / "mirror_policy.py")
mirror_policy = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(mirror_policy)


def test_the_mirrored_world_gets_the_mirrored_action_bit_for_bit():
    masks, goal = flexible_room_masks(12), (0.3, 0.55, 0.1, 0.3)
    seen, mirrored = (mirror_policy.MirrorAveragedPolicy.load(DEFAULT_WEIGHTS) for _ in range(2))
    seen.reset()
    mirrored.reset()
    for mask in masks:
        a = seen.act(mask, goal)
        b = mirrored.act(np.ascontiguousarray(mask[:, ::-1]), (1.0 - goal[0], *goal[1:]))
        assert a[0] == b[0] and a[1] == -b[1]


def test_its_action_is_the_mean_of_the_policy_on_the_view_and_on_its_mirror():
    masks, goal = flexible_room_masks(4), (0.6, 0.5, 0.12, 0.35)
    averaged = mirror_policy.MirrorAveragedPolicy.load(DEFAULT_WEIGHTS)
    direct, mirror = load_control_policy(DEFAULT_WEIGHTS), load_control_policy(DEFAULT_WEIGHTS)
    for p in (averaged, direct, mirror):
        p.reset()
    for mask in masks:
        a = np.array(direct.act(mask, goal), np.float32)
        m = np.array(mirror.act(np.ascontiguousarray(mask[:, ::-1]), (1.0 - goal[0], *goal[1:])), np.float32)
        assert averaged.act(mask, goal).tolist() == [(a[0] + m[0]) / 2, (a[1] - m[1]) / 2]


def test_one_policy_object_cannot_follow_both_streams():
    policy = load_control_policy(DEFAULT_WEIGHTS)
    with pytest.raises(ValueError, match="its own copy"):
        mirror_policy.MirrorAveragedPolicy(policy, policy)


def test_the_agent_acts_on_an_observation_with_the_averaged_policy():
    env = gym.make("UCEVT-FlexibleRoom-v0")
    obs, _ = env.reset(seed=5)
    agent = mirror_policy.MirrorAveraged()
    assert isinstance(agent.policy, mirror_policy.MirrorAveragedPolicy)
    action = agent.act(obs)
    env.close()
    assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
