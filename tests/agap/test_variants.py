"""AGAP's variants for Table 3 and the ensembled-RL members: goal as a vector or absent, the rho/theta reward,
single-goal data."""

import dataclasses
import math

import minari
import numpy as np
import pytest
import torch

from uc_evt_bench.data.collect import CollectConfig, collect
from uc_evt_bench.data.dataset import datasets_root
from uc_evt_bench.data.episode import TeacherConfig
from uc_evt_bench.data.records import goal_box
from uc_evt_bench.hievt.agap.config import AGAPConfig, CQLConfig
from uc_evt_bench.hievt.agap.cql import CQLSAC
from uc_evt_bench.hievt.agap.inputs import network_input
from uc_evt_bench.hievt.agap.policy import AGAPPolicy, load_policy
from uc_evt_bench.hievt.agap.replay import OfflineData, polar_rewards

SMALL = CQLConfig(batch_size=4, seq_len=8, cql_n_actions=3, lr=1e-3)


def test_bad_variant_names_are_refused():
    with pytest.raises(ValueError, match="goal_input must be one of"):
        AGAPConfig(goal_input="text")
    with pytest.raises(ValueError, match="reward must be one of"):
        CQLConfig(reward="pixels")


def test_the_goal_reaches_the_network_as_configured():
    masks = torch.zeros(1, 1, 64, 64, dtype=torch.uint8)
    box = torch.tensor([[[0.5, 0.5, 0.25, 0.5]]])
    x, goal = network_input("image", masks, box)
    assert x.shape == (1, 1, 2, 64, 64) and goal is None and x[0, 0, 1].sum() == 16 * 32
    x, goal = network_input("vector", masks, box)
    assert x.shape == (1, 1, 1, 64, 64) and torch.equal(goal, box)
    x, goal = network_input("none", masks, box)
    assert x.shape == (1, 1, 1, 64, 64) and goal is None
    # conv1 sees 2 planes only with the goal as an image; FC 256 gets 4 more inputs only with the vector goal
    sizes = {g: CQLSAC(AGAPConfig(goal_input=g), SMALL).trunk.aligner.cnn for g in ("image", "vector", "none")}
    assert [sizes[g][0].in_channels for g in ("image", "vector", "none")] == [2, 1, 1]
    assert sizes["vector"][5].in_features == sizes["none"][5].in_features + 4 == 32 * 6 * 6 + 4


@pytest.mark.parametrize("goal_input", ["vector", "none"])
def test_variant_trains_saves_reloads_and_reads_its_goal_as_configured(tmp_path, tiny_root, goal_input):
    with datasets_root(tiny_root):
        data = OfflineData.from_minari(minari.load_dataset("test/flexibleroom/tiny-v0"))
    cfg = AGAPConfig(goal_input=goal_input)
    algo = CQLSAC(cfg, SMALL, seed=1)
    losses = algo.update(data.sample(np.random.default_rng(0), data.sequence_starts(8), 4, 8))
    assert all(math.isfinite(v) for v in losses.values())
    original = AGAPPolicy(cfg, algo.trunk, algo.actor)
    original.save(tmp_path / "p.pt")
    policy = load_policy(tmp_path / "p.pt")
    assert policy.cfg.goal_input == goal_input
    masks = (np.random.default_rng(2).random((1, 64, 64, 3)) * 255).astype(np.uint8)
    assert np.array_equal(original.act(masks[0], (0.5, 0.5, 0.1, 0.3)), policy.act(masks[0], (0.5, 0.5, 0.1, 0.3)))
    # the goal changes the vector-goal policy's action and never the goal-free one's
    policy.reset()
    a1 = policy.act(masks[0], (0.5, 0.5, 0.1, 0.3))
    policy.reset()
    a2 = policy.act(masks[0], (0.2, 0.6, 0.3, 0.6))
    assert np.array_equal(a1, a2) == (goal_input == "none")


def test_polar_reward_is_the_envs_formula_on_the_recorded_ground_truth():
    # rows t = 0, 1, 2; the goal switches at row 2 (from (300, 0) to (200, 20))
    infos = {"rho": [300.0, 375.0, 200.0], "theta": [0.0, 9.0, 20.0],
             "goal_rho": [300.0, 300.0, 200.0], "goal_theta": [0.0, 0.0, 20.0]}
    per_obs, per_step = polar_rewards(infos)
    # per observation, its own goal: 1, 1 - 75/750 - 9/90 = 0.8, 1
    np.testing.assert_allclose(per_obs, [1.0, 0.8, 1.0], rtol=1e-6)
    # step 0 → row 1 under goal 0: 0.8; step 1 → row 2 under row 1's goal (300, 0): 1 - 100/750 - 20/90
    np.testing.assert_allclose(per_step, [0.8, 1 - 100 / 750 - 20 / 90], rtol=1e-6)


def test_polar_data_replaces_rewards_and_the_regression_target(tiny_root):
    with datasets_root(tiny_root):
        ds = minari.load_dataset("test/flexibleroom/tiny-v0")
        iou, polar = OfflineData.from_minari(ds), OfflineData.from_minari(ds, reward="polar")
        first = next(ds.iterate_episodes())
    t = len(first.rewards)
    expected_obs, expected_step = polar_rewards(first.infos)
    np.testing.assert_array_equal(polar.iou[: t + 1], expected_obs)
    np.testing.assert_array_equal(polar.reward[:t], expected_step)
    np.testing.assert_array_equal(iou.reward[:t], np.asarray(first.rewards, np.float32))
    assert np.array_equal(polar.grey, iou.grey) and np.array_equal(polar.action, iou.action)
    with pytest.raises(ValueError, match="reward must be"):
        OfflineData.from_minari(ds, reward="pixels")


def test_fixed_goal_data_holds_one_goal_throughout(tmp_path):
    config = CollectConfig(env_kwargs={"max_steps": 40}, base_seed=11,
                           teacher=TeacherConfig(n_switches=0, fixed_goal=(350.0, -20.0)))
    collect(80, workers=1, dataset_id="test/flexibleroom/left-v0", root=tmp_path, config=config, progress=False)
    with datasets_root(tmp_path):
        ds = minari.load_dataset("test/flexibleroom/left-v0")
        for ep in ds.iterate_episodes():
            assert set(ep.infos["goal_rho"]) == {350.0} and set(ep.infos["goal_theta"]) == {-20.0}
            assert np.all(ep.observations["goal_box"] == np.asarray(goal_box(350.0, -20.0), np.float32))
        other = CollectConfig(env_kwargs={"max_steps": 40}, base_seed=11,
                              teacher=TeacherConfig(n_switches=0, fixed_goal=(200.0, 0.0)))
        with pytest.raises(ValueError, match="another --dataset-id"):
            collect(120, workers=1, dataset_id="test/flexibleroom/left-v0", root=tmp_path, config=other,
                    progress=False)


def test_behaviour_cloning_loss_counts_the_teachers_own_steps_only():
    from uc_evt_bench.hievt.agap.losses import behaviour_cloning_loss

    mode = torch.tensor([[[0.5, 0.0], [1.0, 1.0], [0.0, -0.5]]])
    data = torch.tensor([[[0.0, 0.0], [-1.0, -1.0], [0.0, 0.5]]])
    teacher = torch.tensor([[True, False, True]])
    # (0.5² + 0) and (0 + 1²) over the two teacher steps: (0.25 + 1) / 2; the noise step's 8 is left out
    assert behaviour_cloning_loss(mode, data, teacher).item() == pytest.approx(0.625)
    assert behaviour_cloning_loss(mode, data, torch.zeros(1, 3, dtype=torch.bool)).item() == 0.0
    with pytest.raises(ValueError, match="bc_weight must be >= 0"):
        CQLConfig(bc_weight=-1.0)


def test_teacher_flags_are_the_recorded_noise_steps_negated(tiny_root):
    with datasets_root(tiny_root):
        ds = minari.load_dataset("test/flexibleroom/tiny-v0")
        data = OfflineData.from_minari(ds)
        ep = next(ds.iterate_episodes())
    t = len(ep.rewards)
    noisy = np.asarray(ep.infos["random_action"][:t], bool)
    assert 0 < noisy.sum() < t  # the tiny data has both kinds, so the check below can fail
    np.testing.assert_array_equal(data.teacher[:t], ~noisy)
    batch = data.sample(np.random.default_rng(0), data.sequence_starts(8), 4, 8)
    assert batch.teacher.shape == (4, 8) and batch.teacher.dtype == torch.bool


def test_behaviour_cloning_pulls_the_policys_mode_to_the_teacher(tiny_root):
    with datasets_root(tiny_root):
        data = OfflineData.from_minari(minari.load_dataset("test/flexibleroom/tiny-v0"))
    starts, rng = data.sequence_starts(8), np.random.default_rng(0)
    batch = data.sample(np.random.default_rng(1), starts, 16, 8)

    def clone_error(algo):
        x, goal = network_input("image", batch.grey, batch.goal_box)
        with torch.no_grad():
            _z, h, _ = algo.trunk(x, goal=goal)
            mode, _ = algo.actor(h[:, :-1], deterministic=True)
        err = ((mode - batch.action) ** 2).sum(-1)
        return (err[batch.teacher]).mean().item()

    errors = {}
    for weight in (0.0, 50.0):
        algo = CQLSAC(AGAPConfig(), CQLConfig(batch_size=16, seq_len=8, cql_n_actions=3, lr=1e-3, bc_weight=weight),
                      seed=1)
        for _ in range(80):
            algo.update(data.sample(rng, starts, 16, 8))
        errors[weight] = clone_error(algo)
    assert errors[50.0] < 0.6 * errors[0.0]


def test_an_action_scale_outside_half_to_one_is_refused():
    for scale in (0.3, 1.2):
        with pytest.raises(ValueError, match=r"action_scale must be in \[0.5, 1\]"):
            AGAPConfig(action_scale=scale)


def test_a_scaled_actor_learns_the_data_in_its_units_and_acts_in_the_envs(tmp_path, tiny_root):
    with datasets_root(tiny_root):
        data = OfflineData.from_minari(minari.load_dataset("test/flexibleroom/tiny-v0"))
    batch = data.sample(np.random.default_rng(0), data.sequence_starts(8), 4, 8)
    scaled = CQLSAC(AGAPConfig(action_scale=0.8), SMALL, seed=1)
    # The same update as the unscaled algorithm's on the data's actions times 0.8, to the last bit.
    plain = CQLSAC(AGAPConfig(), SMALL, seed=1)
    torch.manual_seed(5)
    scaled_losses = scaled.update(batch)
    torch.manual_seed(5)
    plain_losses = plain.update(dataclasses.replace(batch, action=batch.action * 0.8))
    assert scaled_losses == plain_losses
    # Acting, the actor's tanh output is divided by 0.8 and clipped to the env's box, and the file keeps the scale.
    policy = AGAPPolicy(AGAPConfig(action_scale=0.8), scaled.trunk, scaled.actor)
    policy.save(tmp_path / "p.pt")
    reloaded, unscaled = load_policy(tmp_path / "p.pt"), AGAPPolicy(AGAPConfig(), scaled.trunk, scaled.actor)
    assert reloaded.cfg.action_scale == 0.8
    masks = (np.random.default_rng(2).random((6, 64, 64, 3)) * 255).astype(np.uint8)
    for mask in masks:
        actor_units = unscaled.act(mask, (0.5, 0.5, 0.1, 0.3))
        expected = np.clip(actor_units / np.float32(0.8), -1.0, 1.0)
        np.testing.assert_allclose(reloaded.act(mask, (0.5, 0.5, 0.1, 0.3)), expected, rtol=1e-6)
    np.testing.assert_array_equal(reloaded._env_command(np.float32([0.5, -0.9])), [0.625, -1.0])  # -1.125 clipped
