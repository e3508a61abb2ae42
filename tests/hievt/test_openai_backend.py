"""The openai backend against a real chat-completions server on 127.0.0.1."""

import pytest

from uc_evt_bench.geometry import polar_to_bbox
from uc_evt_bench.hievt.aligner import SemanticSpatialGoalAligner
from uc_evt_bench.hievt.llm import SYSTEM_PROMPT, BackendError, parse_reply

GOOD = ("**Target category:** [person]\n**Bounding Box Increment:** The box is near the center; to get closer it "
        "should grow without horizontal change, with a slight increase of cy.[0.0, 0.05, 0.03, 0.17].")


def _aligner(server, **kw):
    return SemanticSpatialGoalAligner("openai", memory_bank=None, base_url=server.base_url, model="tiny",
                                      api_key="k", **kw)


def test_good_reply_gives_current_box_plus_increment(chat_server):
    chat_server.reply = GOOD
    current = (0.51, 0.57, 0.07, 0.14)  # the paper's prompt example
    goal = _aligner(chat_server, timeout_s=5).align("Get closer to the person.", current)
    assert goal.accepted and goal.source == "llm" and goal.category == "person"
    assert goal.delta == pytest.approx((0.0, 0.05, 0.03, 0.17))
    assert goal.bbox == pytest.approx((0.51, 0.62, 0.10, 0.31))  # 0.57 + 0.05, 0.07 + 0.03, 0.14 + 0.17
    sent = chat_server.requests[0]
    assert sent["path"] == "/v1/chat/completions" and sent["auth"] == "Bearer k"
    assert sent["body"]["model"] == "tiny"
    assert sent["body"]["messages"][0] == {"role": "system", "content": SYSTEM_PROMPT}
    assert sent["body"]["messages"][1]["content"] == (
        'Instruction: "Get closer to the person."\nCurrent bounding box: [0.51, 0.57, 0.07, 0.14].')


def test_settings_come_from_the_environment(chat_server, monkeypatch):
    chat_server.reply = GOOD.replace("[person]", "[red car]")
    monkeypatch.setenv("HIEVT_OPENAI_BASE_URL", chat_server.base_url)
    monkeypatch.setenv("HIEVT_OPENAI_MODEL", "env-model")
    monkeypatch.setenv("HIEVT_OPENAI_TIMEOUT_S", "3")
    goal = SemanticSpatialGoalAligner("openai", memory_bank=None).align("Follow the red car closer", None)
    assert (goal.category, goal.attributes) == ("car", ("red",))
    assert chat_server.requests[0]["body"]["model"] == "env-model"


def test_timeout_keeps_the_current_goal_with_a_reason(chat_server):
    chat_server.mode, chat_server.delay_s, chat_server.reply = "slow", 2.0, GOOD
    current = polar_to_bbox(400.0, 0.0)
    goal = _aligner(chat_server, timeout_s=0.3).align("Move closer", current)
    assert not goal.accepted and goal.bbox == current and goal.delta == (0.0, 0.0, 0.0, 0.0)
    assert "no answer within 0.3 s" in goal.reason and goal.latency_s < 1.5


def test_http_500_is_reported_and_logged(chat_server, caplog):
    chat_server.mode = "error"
    with caplog.at_level("WARNING", logger="uc_evt_bench.hievt.aligner"):
        goal = _aligner(chat_server, timeout_s=5).align("Move closer", polar_to_bbox(400.0, 0.0))
    assert not goal.accepted and "HTTP 500" in goal.reason and "model crashed" in goal.reason
    # the agent keeps its goal silently on a rejection, so the failure must reach the log
    assert [r.levelname for r in caplog.records] == ["WARNING"]
    assert caplog.records[0].getMessage() == f"instruction 'Move closer' kept the current goal: {goal.reason}"


@pytest.mark.parametrize("reply, why", [
    ("Sure! I will move closer now.", "lacks '**Bounding Box Increment:**'"),
    ("**Target category:** [person]\n**Bounding Box Increment:** bigger, about 0.2", "no [dcx, dcy, dw, dh]"),
    ("**Bounding Box Increment:** [0.0, 0.0, -0.5, 0.1]", "gives no valid box"),
])
def test_wrong_format_is_reported(chat_server, reply, why):
    chat_server.reply = reply
    goal = _aligner(chat_server, timeout_s=5).align("Move closer", polar_to_bbox(400.0, 0.0))
    assert not goal.accepted and why in goal.reason


def test_non_json_answer_is_reported(chat_server):
    chat_server.mode = "garbage"
    goal = _aligner(chat_server, timeout_s=5).align("Move closer", polar_to_bbox(400.0, 0.0))
    assert not goal.accepted and "not a chat-completions answer" in goal.reason


def test_unreachable_server_is_reported():
    goal = SemanticSpatialGoalAligner("openai", memory_bank=None, base_url="http://127.0.0.1:9/v1",
                                      timeout_s=1).align("Move closer", None)
    assert not goal.accepted and "cannot reach" in goal.reason


def test_reply_parser_takes_the_last_vector_after_the_marker():
    reply = ("**Target category:** [person]\n**Bounding Box Increment:** from [0.5, 0.5, 0.1, 0.2] the box "
             "shifts left.[-0.1, 0.0, 0.0, 0.0]")
    assert parse_reply(reply) == ("person", (), (-0.1, 0.0, 0.0, 0.0))
    with pytest.raises(BackendError, match="empty"):
        parse_reply("  ")
