"""The ``vla`` baseline (baselines/vla.py) against a real HTTP server on loopback speaking OpenVLA's /act format."""

import numpy as np
import pytest

from baselines.vla import VLAAgent, action_from_answer
from uc_evt_bench.hievt.llm import BackendError, BackendUnreachable
from uc_evt_bench.runner.executors import EpisodeWorker
from uc_evt_bench.runner.episode import Clock
from uc_evt_bench.runner.loading import resolve
from uc_evt_bench.runner.protocols import make_jobs

from remote_support import assert_stops_for_the_step_and_is_counted


def observation():
    rgb = np.arange(4 * 4 * 3, dtype=np.uint8).reshape(4, 4, 3)
    return {"mask": np.zeros((4, 4, 3), np.uint8), "rgb": rgb, "instruction": "Keep the person on the left."}


def test_each_step_sends_the_rgb_view_and_the_instruction_and_takes_the_two_numbers(act_server):
    agent = VLAAgent(base_url=act_server.base_url, timeout_s=5)
    np.testing.assert_array_equal(agent.act(observation()), np.float32([0.25, -0.5]))
    sent = act_server.requests[0]
    assert sent["path"] == "/act" and sent["keys"] == ["image", "instruction"]
    assert sent["instruction"] == "Keep the person on the left."
    np.testing.assert_array_equal(sent["image"], observation()["rgb"])  # byte for byte, shape (4, 4, 3)
    act_server.action = np.float32([3.0, -1.5, 0.7])  # a wider head: the first two, clipped to the env's range
    np.testing.assert_array_equal(agent.act(observation()), np.float32([1.0, -1.0]))


def test_a_plain_json_list_answer_is_read_too():
    np.testing.assert_array_equal(action_from_answer(b"[0.5, 0.125, 0.0]"), np.float32([0.5, 0.125]))
    for bad in (b"[0.5]", b'"forward"', b"[NaN, 0.1]", b"<html>"):
        with pytest.raises(BackendError):
            action_from_answer(bad)


@pytest.mark.parametrize("mode, why", [("error", "HTTP 500"), ("short", "at least two finite numbers"),
                                       ("slow", "no answer within")])
def test_an_unusable_answer_stops_the_tracker_for_that_step_and_is_counted(act_server, mode, why):
    act_server.mode, act_server.delay_s = mode, 1.0
    assert_stops_for_the_step_and_is_counted(VLAAgent(base_url=act_server.base_url, timeout_s=0.3), observation(), why)


def test_a_server_that_cannot_be_reached_raises_and_a_missing_view_is_refused(closed_port):
    agent = VLAAgent(base_url=f"http://127.0.0.1:{closed_port}", timeout_s=2)
    with pytest.raises(BackendUnreachable, match="cannot reach"):
        agent.act(observation())
    with pytest.raises(ValueError, match="needs observation\\['rgb'\\]"):
        agent.act({"mask": np.zeros((4, 4, 3), np.uint8), "instruction": "x"})


def test_the_runner_gives_the_registered_vla_the_rgb_view_and_the_same_episode(act_server, monkeypatch):
    monkeypatch.setenv("HIEVT_VLA_URL", act_server.base_url)
    spec = resolve("vla")
    assert spec.target == "baselines.vla:VLAAgent"
    job = make_jobs("main", "FlexibleRoom", 1, env_kwargs=(("max_steps", 12),))[0]
    record = EpisodeWorker(spec, Clock()).run(job)  # the agent built from its name, as a runner worker does
    assert record["length"] == len(act_server.requests) == 12  # one request a step, every one with a view
    assert all(r["image"].shape == (64, 64, 3) and r["image"].dtype == np.uint8 for r in act_server.requests)

    class SameActions:  # a mask-only agent driving as the server did
        def reset(self, seed=None):
            pass

        def act(self, observation):
            assert "rgb" not in observation
            return np.float32([0.25, -0.5])

    plain = EpisodeWorker(resolve("random"), Clock(), agent=SameActions()).run(job)
    assert plain["return"] == record["return"] and plain["length"] == record["length"]  # the view changes nothing
