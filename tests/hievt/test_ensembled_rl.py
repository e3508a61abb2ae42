"""The ensembled-RL baseline: the instruction picks one of four goal-free policies."""

import numpy as np
import pytest

from baselines.ensembled_rl import MEMBERS, EnsembledRL, nearest_member
from uc_evt_bench.runner.loading import resolve
from uc_evt_bench.task.goals import Goal

torch = pytest.importorskip("torch")


def test_nearest_member_scales_by_the_goal_ranges():
    assert nearest_member(Goal(210, 2)) == "close"
    assert nearest_member(Goal(520, -4)) == "far"
    # (330, -12): far is 120/400 = 0.3 and 12/50 = 0.24 away (0.146), left 20/400 and 8/50 (0.028)
    assert nearest_member(Goal(330, -12)) == "left"
    assert nearest_member(Goal(350, 10.1)) == "right"  # right by 9.9° against far's 100 cm and 10.1°


def _members(tmp_path, goal_input="none"):
    from uc_evt_bench.hievt.agap.config import AGAPConfig
    from uc_evt_bench.hievt.agap.networks import RecurrentTrunk, TanhGaussianActor
    from uc_evt_bench.hievt.agap.policy import AGAPPolicy

    cfg = AGAPConfig(goal_input=goal_input)
    for k, name in enumerate(MEMBERS):
        torch.manual_seed(k)  # four different networks
        AGAPPolicy(cfg, RecurrentTrunk(cfg), TanhGaussianActor(cfg)).save(tmp_path / f"{name}.pt")
    return tmp_path


def test_the_instruction_picks_the_member_and_a_new_member_starts_fresh(tmp_path, aligner):
    agent = EnsembledRL(weights_dir=_members(tmp_path), aligner=aligner)
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[20:50, 30:34] = 255
    picks = []
    for text in ("Keep the person in the close center.", "Keep the person on the left of the view.",
                 "Keep the person on the right of the view.", "Keep the person in the far-away center."):
        action = agent.act({"mask": mask, "instruction": text})
        picks.append(agent.active)
        assert action.shape == (2,) and np.all(np.abs(action) <= 1)
    assert picks == ["close", "left", "right", "far"]
    # the action is the active member's own, from a fresh LSTM state at its first step
    agent.reset()
    agent.act({"mask": mask, "instruction": "Keep the person in the close center."})
    far = "Keep the person in the far-away center."
    got = [agent.act({"mask": mask, "instruction": far}) for _ in range(2)]
    member = agent.members["far"]
    member.reset()
    expected = [member.act(mask, (0.5, 0.5, 0.0, 0.0)) for _ in range(2)]
    assert all(np.array_equal(g, e) for g, e in zip(got, expected))


def test_a_goal_conditioned_member_is_refused(tmp_path, aligner):
    with pytest.raises(ValueError, match="--goal-input none"):
        EnsembledRL(weights_dir=_members(tmp_path, goal_input="image"), aligner=aligner)


def test_ensembled_rl_and_the_ablations_are_registered_agents():
    assert resolve("ensembled-rl").target == "baselines.ensembled_rl:EnsembledRL"
    assert resolve("hievt-vector-goal").target == "uc_evt_bench.hievt.ablations:HIEVTVectorGoal"
    assert resolve("hievt-no-reward-regression").target == "uc_evt_bench.hievt.ablations:HIEVTNoRewardRegression"
    assert resolve("hievt-polar-reward").target == "uc_evt_bench.hievt.ablations:HIEVTPolarReward"


def test_each_ablation_ships_its_own_weights_with_the_goal_input_its_name_says():
    from uc_evt_bench.assets import ASSETS
    from uc_evt_bench.data.records import goal_box
    from uc_evt_bench.hievt.agap import load_policy

    weights = ASSETS / "weights"
    files = {"hievt-no-action-scale": "agap_flexibleroom_no_action_scale.pt",
             "vector-goal": "agap_flexibleroom_vector_goal.pt",
             "no-reward-regression": "agap_flexibleroom_no_reward_regression.pt",
             "polar-reward": "agap_flexibleroom_polar_reward.pt"}
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[20:44, 36:44] = 255  # a white target a little right of the centre
    actions = {}
    for name, file in files.items():
        policy = load_policy(weights / file)
        assert policy.cfg.goal_input == ("vector" if name == "vector-goal" else "image"), name
        policy.reset()
        actions[name] = tuple(np.round(policy.act(mask, goal_box(350, -20)), 6))
    assert len(set(actions.values())) == 4, actions  # four different networks, not one file shipped twice


def test_each_ablation_agent_acts_with_its_own_file(aligner):
    from uc_evt_bench.assets import ASSETS
    from uc_evt_bench.data.records import goal_box
    from uc_evt_bench.hievt import ablations
    from uc_evt_bench.hievt.agap import load_policy

    mask = np.zeros((64, 64, 3), np.uint8)
    mask[20:44, 36:44] = 255
    for agent_class, file in ((ablations.HIEVTVectorGoal, "agap_flexibleroom_vector_goal.pt"),
                              (ablations.HIEVTNoRewardRegression, "agap_flexibleroom_no_reward_regression.pt"),
                              (ablations.HIEVTPolarReward, "agap_flexibleroom_polar_reward.pt")):
        agent, own = agent_class(aligner=aligner), load_policy(ASSETS / "weights" / file)
        agent.policy.reset()
        own.reset()
        for _ in range(3):  # the LSTM's state carried: the same file gives the same actions step after step
            np.testing.assert_array_equal(agent.policy.act(mask, goal_box(350, -20)), own.act(mask, goal_box(350, -20)))
        assert agent.policy.training == own.training, agent_class.__name__
