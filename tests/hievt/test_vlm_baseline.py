"""The ``vlm`` baseline (baselines/vlm.py) against a real chat-completions server on loopback."""

import numpy as np
import pytest

from baselines.vlm import ACTIONS, SYSTEM_PROMPT, VLMAgent, action_from_reply
from uc_evt_bench.geometry import clip_bbox, polar_to_bbox
from uc_evt_bench.hievt.llm import BackendUnreachable, OpenAIChatBackend
from uc_evt_bench.runner.episode import make_env, run_episode
from uc_evt_bench.runner.loading import build, resolve
from uc_evt_bench.runner.protocols import make_jobs

from remote_support import assert_stops_for_the_step_and_is_counted


def agent_for(server, **kwargs) -> VLMAgent:
    return VLMAgent(OpenAIChatBackend(base_url=server.base_url, model="test-model", api_key="k", **kwargs))


def observation(instruction: str) -> dict:
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[16:48, 24:40] = 255  # the target: columns 24-39, rows 16-47 -> centre (32, 32) px, 16 x 32 px
    return {"mask": mask, "instruction": instruction}


def test_each_step_asks_with_the_papers_prompt_and_the_two_boxes(chat_server):
    chat_server.reply = "[output:] [Control Action]: turn left"
    agent = agent_for(chat_server, timeout_s=5)
    np.testing.assert_array_equal(agent.act(observation("Keep the person on the left.")), np.float32([0.5, -1.0]))
    sent = chat_server.requests[0]
    assert sent["path"] == "/v1/chat/completions" and sent["auth"] == "Bearer k"
    assert sent["body"]["model"] == "test-model"
    system, user = sent["body"]["messages"]
    assert system == {"role": "system", "content": SYSTEM_PROMPT}
    assert SYSTEM_PROMPT.startswith("You are an intelligent tracking agent")
    # "on the left" is bbox-pid's LEFT goal (rho* 350 cm, theta* -20 deg): the box of a reference person there
    goal = clip_bbox(polar_to_bbox(350.0, -20.0))
    assert user["content"] == ("Goal bounding box: [" + ", ".join(f"{v:.3f}" for v in goal) + "]\n"
                               "Target bounding box: [0.500, 0.500, 0.250, 0.500]")
    agent.act({**observation("Keep the person on the left."), "mask": np.zeros((64, 64, 3), np.uint8)})
    assert chat_server.requests[1]["body"]["messages"][1]["content"].endswith(
        "Target bounding box: none (the target is not in view)")


@pytest.mark.parametrize("reply, name, rate", [("move forward", "move forward", (1.0, 0.0)),
                                               ("Turn Right.", "turn right", (0.5, 1.0)),
                                               ("I would turn left, but: [output:] [stop]", "stop", (0.0, 0.0)),
                                               ("Move backward", "move backward", (-1.0, 0.0))])
def test_the_last_action_name_in_the_reply_is_taken(reply, name, rate):
    assert action_from_reply(reply) == name
    assert ACTIONS[name] == rate  # [linear, angular]; a turn drives at half speed (0.25 m per 15°)


@pytest.mark.parametrize("mode, reply, why", [("good", "Sure, here you go.", "names none of"),
                                               ("error", "", "HTTP 500"),
                                               ("garbage", "", "not a chat-completions answer"),
                                               ("slow", "move forward", "no answer within")])
def test_an_unusable_answer_stops_the_tracker_for_that_step_and_is_counted(chat_server, mode, reply, why):
    chat_server.mode, chat_server.reply, chat_server.delay_s = mode, reply, 1.0
    agent = agent_for(chat_server, timeout_s=0.3)
    assert_stops_for_the_step_and_is_counted(agent, observation("Follow the person."), why)


def test_a_server_that_cannot_be_reached_raises(closed_port):
    agent = VLMAgent(OpenAIChatBackend(base_url=f"http://127.0.0.1:{closed_port}/v1", timeout_s=2))
    with pytest.raises(BackendUnreachable, match="cannot reach"):
        agent.act(observation("Follow the person."))


def test_the_runner_plays_a_registered_vlm_episode_against_the_server(chat_server, monkeypatch):
    chat_server.reply = "move forward"
    monkeypatch.setenv("HIEVT_OPENAI_BASE_URL", chat_server.base_url)
    spec = resolve("vlm")
    assert spec.target == "baselines.vlm:VLMAgent"
    job = make_jobs("main", "FlexibleRoom", 1, env_kwargs=(("max_steps", 20),))[0]
    agent = build(spec)  # as the runner makes it: settings from the environment
    record = run_episode(agent, "vlm", make_env(job), job)
    assert len(chat_server.requests) == record["length"]  # one request per step
    assert record["length"] >= 1 and agent.failures == []
