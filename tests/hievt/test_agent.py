"""The ``hievt`` agent: aligner + AGAP from the shipped weights, through the env and the runner's loader."""

import numpy as np
import pytest

from uc_evt_bench.geometry import polar_to_bbox
from uc_evt_bench.hievt.agent import (DEFAULT_WEIGHTS, NO_ACTION_SCALE_WEIGHTS, HIEVTAgent, HIEVTExitSearchAgent,
                                      HIEVTNoActionScaleAgent, HIEVTProgressSearchAgent)
from uc_evt_bench.world.camera import target_box
from uc_evt_bench.runner.loading import resolve

pytest.importorskip("torch")


def test_target_box_of_the_white_pixels():
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[16:48, 30:34] = 255
    mask[0:8, 0:8] = (220, 60, 60)  # another person is not the target
    assert target_box(mask) == pytest.approx((0.5, 0.5, 4 / 64, 0.5))
    assert target_box(np.zeros((64, 64, 3), np.uint8)) is None


def _episode(agent, env, seed):
    obs, info = env.reset(seed=seed)
    agent.reset(seed)
    actions, done = [], False
    while not done:
        action = agent.act(obs)
        actions.append(action)
        obs, _, term, trunc, info = env.step(action)
        done = term or trunc
    return np.array(actions), info


def test_hievt_runs_an_episode_from_the_shipped_weights_and_repeats_it(aligner, make_env):
    agent = HIEVTAgent(aligner=aligner)
    env = make_env(max_steps=60)
    first, info = _episode(agent, env, 3)
    again, _ = _episode(agent, env, 3)
    assert len(first) == info["step"] and first.shape[1] == 2
    assert np.all(np.abs(first) <= 1.0)
    np.testing.assert_array_equal(first, again)


def test_relative_instruction_moves_the_goal_in_force(aligner):
    agent = HIEVTAgent(aligner=aligner)
    mask = np.zeros((64, 64, 3), np.uint8)
    agent.act({"mask": mask, "instruction": "Keep the person in the far-away center."})
    far = agent._goal
    agent.act({"mask": mask, "instruction": "Move the person closer."})
    assert far == pytest.approx(polar_to_bbox(450, 0), abs=0.02)
    assert agent._goal[3] > far[3]  # closer: a taller box


def test_the_asynchronous_agent_adopts_each_aligned_goal_once_the_service_has_it(aligner):
    # The paper's HIEVT aligns in the background: the policy acts at once on the goal it has, and takes the
    # new one at the first step after the aligner's answer.
    mask = np.zeros((64, 64, 3), np.uint8)
    agent = HIEVTAgent(aligner=aligner, asynchronous=True)
    agent.reset(0)
    for text, rho_cm in (("Keep the person in the far-away center.", 450), ("Move the person closer.", None)):
        before = agent._goal
        agent.act({"mask": mask, "instruction": text})
        assert agent.service.wait_idle(30)
        agent.act({"mask": mask, "instruction": text})
        if rho_cm is not None:
            assert agent._goal == pytest.approx(polar_to_bbox(rho_cm, 0), abs=0.02)
        else:  # relative: applied to the goal in force, as the synchronous agent does
            assert agent._goal[3] > before[3]
    service = agent.service
    agent.reset(1)  # the next episode keeps the service and its one worker thread, without the old goal
    assert agent.service is service and agent._goal is None and service.latest() is None
    agent.close()
    assert agent.service is None
    with pytest.raises(RuntimeError, match="the goal service is closed"):
        service.submit("Keep the person on the left.")
    with pytest.raises(RuntimeError, match="the goal service is closed"):
        service.reset()


def test_hievt_is_a_registered_agent():
    assert resolve("hievt").target == "uc_evt_bench.hievt.agent:HIEVTAgent"


def test_hievt_is_the_scaled_run_with_the_memory_plane_on_the_exit_backing_teachers_data(aligner):
    from uc_evt_bench.hievt.agap.policy import load_policy

    made = load_policy(DEFAULT_WEIGHTS).training
    assert made["update"] == 3000 and made["config"]["agap"]["action_scale"] == 0.9
    assert made["config"]["dataset_id"] == "ucevt/flexibleroom/noisy-pid-exit-speeds-v0" and made["config"]["seed"] == 3
    assert made["config"]["agap"]["memory_input"] == "last-seen"
    assert made["config"]["cql"]["shift_px"] == 4 and made["machines"][0]["cpu"].startswith("AMD EPYC")
    agent = HIEVTAgent(aligner=aligner)
    assert agent.policy.cfg.action_scale == 0.9 and agent.policy.cfg.memory_input == "last-seen"
    # a full-rate turn: the actor's tanh stays below 1, so divided by 0.9 and clipped it reaches the env's ±1
    assert agent.policy._env_command(np.array([0.95, -0.93], np.float32)).tolist() == pytest.approx([1.0, -1.0])


def test_which_policy_each_hievt_agent_runs_over(aligner):
    from uc_evt_bench.hievt.agap.policy import load_policy

    assert resolve("hievt-no-action-scale").target == "uc_evt_bench.hievt.agent:HIEVTNoActionScaleAgent"
    assert load_policy(NO_ACTION_SCALE_WEIGHTS).cfg.action_scale == 1.0
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[20:44, 36:44] = 255  # a white target a little right of the centre
    actions = {}
    for agent in (HIEVTNoActionScaleAgent, HIEVTExitSearchAgent, HIEVTProgressSearchAgent, HIEVTAgent):
        made = agent(aligner=aligner)
        actions[agent.__name__] = tuple(made.act({"mask": mask, "instruction": "Keep the person close."}))
        assert made.policy.cfg.action_scale == (1.0 if agent is HIEVTNoActionScaleAgent else 0.9), agent
    # the target in view: the reflexes leave AGAP's action, so the agents over one policy act alike
    assert actions["HIEVTAgent"] == actions["HIEVTExitSearchAgent"] == actions["HIEVTProgressSearchAgent"], actions
    assert actions["HIEVTAgent"] != actions["HIEVTNoActionScaleAgent"], actions
