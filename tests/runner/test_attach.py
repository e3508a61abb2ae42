"""A privileged agent's ``attach(env)``: the runner hands it the episode's env after each reset; ``planned-oracle``."""

import numpy as np
import pytest

from uc_evt_bench.planned_oracle import PlannedAtTaskDistance
from uc_evt_bench.runner.episode import AgentError, make_env, run_episode
from uc_evt_bench.runner.loading import build, resolve
from uc_evt_bench.runner.protocols import make_jobs
from uc_evt_bench.runner.replay import EpisodeReplay

JOB = make_jobs("main", "Supermarket", 1, seed=1_000_003, env_kwargs=(("max_steps", 150),))[0]


class Recorder:
    privileged = True

    def __init__(self):
        self.events, self.envs = [], []

    def reset(self, seed=None):
        self.events.append("reset")

    def attach(self, env):
        self.events.append("attach")
        self.envs.append(env)
        self.tracker_at_attach = (env.unwrapped.world.tracker.x, env.unwrapped.world.tracker.y)

    def act(self, observation, info):
        self.events.append("act")
        return np.zeros(2, np.float32)


class Unprivileged(Recorder):
    privileged = False

    def act(self, observation):
        self.events.append("act")
        return np.zeros(2, np.float32)


def test_a_privileged_agent_is_attached_to_the_episodes_env_after_its_reset_and_before_its_first_act():
    job = make_jobs("main", "FlexibleRoom", 2, seed=1_000_005, env_kwargs=(("max_steps", 6),))
    env, agent = make_env(job[0]), Recorder()
    for j in job:  # the runner keeps one env per scene: each episode attaches again
        run_episode(agent, "recorder", env, j)
        start = env.unwrapped.world.tracker  # the agent stands still, so the tracker is where the reset put it
        assert agent.tracker_at_attach == (start.x, start.y)  # attached after this episode's reset
    assert agent.events == ["reset", "attach"] + ["act"] * 6 + ["reset", "attach"] + ["act"] * 6
    assert agent.envs == [env, env]
    env.close()


def test_an_unprivileged_agent_is_never_handed_the_env():
    agent = Unprivileged()
    run_episode(agent, "unprivileged", make_env(JOB), JOB)
    assert "attach" not in agent.events and agent.events[0] == "reset"


def test_an_attach_that_raises_is_an_agent_error_that_says_so():
    class Broken(Recorder):
        def attach(self, env):
            raise KeyError("map")

    with pytest.raises(AgentError, match=r"'broken' raised KeyError: 'map' in attach\(\) of UCEVT-Supermarket-v0"):
        run_episode(Broken(), "broken", make_env(JOB), JOB)


def test_the_planned_oracle_is_the_task_distance_oracle_and_keeps_a_supermarket_target():
    record = run_episode(build(resolve("planned-oracle")), "planned-oracle", make_env(JOB), JOB)
    assert record["end_reason"] == "max_steps" and record["length"] == 150
    # The same actions as the oracle class driven by hand on the same seeded episode.
    env = make_env(JOB)
    obs, info = env.reset(seed=JOB.seed)
    oracle = PlannedAtTaskDistance(env)
    oracle.reset(JOB.seed)
    replay = EpisodeReplay(build(resolve("planned-oracle")), JOB)
    for (_o, _i, action), _ in zip(replay, range(40)):
        expected = oracle.act(obs, info)
        np.testing.assert_array_equal(action, expected)
        obs, _r, _t, _tr, info = env.step(expected)
    env.close(), replay.close()
    assert PlannedAtTaskDistance.FOLLOW_WITHIN_CM is None  # the instruction's rho*, not the 250 cm cap


def test_the_planned_oracle_outside_the_runner_says_it_needs_the_env():
    agent = build(resolve("planned-oracle"))
    agent.reset(seed=0)
    env = make_env(JOB)
    obs, info = env.reset(seed=JOB.seed)
    with pytest.raises(RuntimeError, match=r"reads the world: call attach\(env\) after each env.reset"):
        agent.act(obs, info)
    env.close()
