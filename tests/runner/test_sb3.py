"""Stable-Baselines3: the observation wrapper trains PPO out of the box, and models run in the benchmark."""

import gymnasium as gym
import numpy as np
import pytest

from cli_support import load, run_cli
from uc_evt_bench.agents.observation import GoalObservation, InstructionEncoder
from uc_evt_bench.agents.sb3 import SB3Agent, load_sb3_policy
from uc_evt_bench.runner.evaluate import RunConfig, evaluate

sb3 = pytest.importorskip("stable_baselines3",
                          reason="stable-baselines3 is not installed (pip install 'uc-evt-bench[sb3]')")


@pytest.fixture(autouse=True)
def _sb3_logs_in_tmp_path(tmp_path, monkeypatch):
    """SB3 makes a log folder per model, by default a new /tmp/SB3-<time> that nobody removes."""
    monkeypatch.setenv("SB3_LOGDIR", str(tmp_path / "sb3_logs"))


def test_goal_vector_follows_absolute_and_relative_instructions():
    enc = InstructionEncoder("goal")
    # (350 - 400) / 200 = -0.25, -20 / 25 = -0.8; "closer" takes 350 to 200 cm: (200 - 400) / 200 = -1.
    assert enc("Keep the person on the left.").tolist() == pytest.approx([-0.25, -0.8])
    assert enc("Keep the person on the left.").tolist() == pytest.approx([-0.25, -0.8])  # same text: no change
    assert enc("Move the person closer.").tolist() == pytest.approx([-1.0, -0.8])
    enc.reset()
    assert enc("Keep the person in the far center.").tolist() == pytest.approx([0.25, 0.0])
    with pytest.raises(ValueError, match="not in the instruction table"):
        enc("Dance.")


def test_token_ids_pad_and_mark_unknown_words():
    enc = InstructionEncoder("tokens")
    ids = enc("Move further away, robot!")
    assert ids.shape == (16,) and ids[3] == 1 and (ids[4:] == 0).all() and (ids[:3] > 1).all()
    assert enc.space.contains(ids)


def test_ppo_trains_on_the_wrapped_env_and_runs_in_the_benchmark(tmp_path):
    env = GoalObservation(gym.make("UCEVT-FlexibleRoom-v0", max_steps=30))
    assert set(env.observation_space.spaces) == {"mask", "goal"}
    model = sb3.PPO("MultiInputPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(192)  # a few hundred steps: it trains, not that it learns
    path = tmp_path / "ppo_tracker.zip"
    model.save(path)

    # Save -> load -> the same actions, through the adapter, on the raw env's observations.
    raw = gym.make("UCEVT-FlexibleRoom-v0", max_steps=30)
    obs, _ = raw.reset(seed=4)
    direct, loaded = SB3Agent(model), SB3Agent(load_sb3_policy(path))
    for agent in (direct, loaded):
        agent.reset(seed=4)
    for _ in range(5):
        a, b = direct.act(obs), loaded.act(obs)
        assert np.array_equal(a, b) and a.shape == (2,)
        obs, *_ = raw.step(a)

    doc = evaluate(RunConfig(agent=str(path), scenes="FlexibleRoom", episodes=2, env_kwargs=(("max_steps", 30),),
                             out=tmp_path / "r.json", workers=1, progress=False))
    assert doc["agent"]["source"] == "sb3 zip" and doc["agent"]["name"] == "MultiInputActorCriticPolicy"
    assert [r["length"] for r in doc["episodes"]] == [r["length"] for r in load(tmp_path / "r.json")["episodes"]]


def test_token_mode_trains_too():
    env = GoalObservation(gym.make("UCEVT-FlexibleRoom-v0", max_steps=30), mode="tokens")
    model = sb3.PPO("MultiInputPolicy", env, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(32)
    agent = SB3Agent(model)
    assert agent.encoder.mode == "tokens"
    obs, _ = gym.make("UCEVT-FlexibleRoom-v0").reset(seed=0)
    assert agent.act(obs).shape == (2,)


def test_a_zip_that_is_not_a_model_is_a_clear_error(tmp_path):
    import zipfile

    bad = tmp_path / "notes.zip"
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("readme.txt", "hello")
    proc = run_cli("--agent", str(bad), "--out", str(tmp_path / "r.json"), cwd=tmp_path)
    assert proc.returncode == 2 and "notes.zip" in proc.stderr and "not a Stable-Baselines3 model" in proc.stderr
