"""The asynchronous goal service: control reads the old goal at once while a slow backend works."""

import time

import pytest

from uc_evt_bench.geometry import polar_to_bbox
from uc_evt_bench.hievt.aligner import SemanticSpatialGoalAligner
from uc_evt_bench.hievt.service import GoalService

REPLY = "**Target category:** [person]\n**Bounding Box Increment:** closer.[0.0, 0.02, 0.03, 0.1]"


def test_old_goal_is_served_while_a_slow_backend_works(chat_server):
    chat_server.mode, chat_server.delay_s, chat_server.reply = "slow", 0.6, REPLY
    aligner = SemanticSpatialGoalAligner("openai", memory_bank=None, base_url=chat_server.base_url, timeout_s=5)
    first = SemanticSpatialGoalAligner(memory_bank=None).align("keep the person on the left", None)
    with GoalService(aligner, initial=first) as service:
        current = polar_to_bbox(400.0, 0.0)
        service.submit("get closer", current)
        reads, start = [], time.perf_counter()
        while time.perf_counter() - start < 0.3:  # a 50 Hz control loop for 0.3 s
            t = time.perf_counter()
            reads.append((service.latest(), time.perf_counter() - t))
            time.sleep(0.02)
        assert all(goal is first for goal, _ in reads) and max(dt for _, dt in reads) < 0.005
        assert service.busy
        assert service.wait_idle(timeout_s=5)
        new = service.latest()
        assert new is not first and new.bbox == pytest.approx((0.5, current[1] + 0.02, current[2] + 0.03,
                                                               current[3] + 0.1))


def test_failing_backend_keeps_the_goal_and_records_why(chat_server):
    chat_server.mode = "error"
    aligner = SemanticSpatialGoalAligner("openai", memory_bank=None, base_url=chat_server.base_url, timeout_s=5)
    first = SemanticSpatialGoalAligner(memory_bank=None).align("keep the person far in the center", None)
    with GoalService(aligner, initial=first) as service:
        service.submit("move closer")
        assert service.wait_idle(timeout_s=5)
        assert service.latest() is first
        assert "HTTP 500" in service.reasons[-1] and not service.last_result().accepted


def test_an_aligner_that_answers_none_is_noted_and_the_service_goes_on():
    class Silent:  # a custom aligner that returns nothing (before session 38 the worker thread died on it)
        calls = 0

        def align(self, instruction, box):
            Silent.calls += 1
            return None

    with GoalService(Silent()) as service:
        service.submit("move closer")
        assert service.wait_idle(timeout_s=5)
        service.submit("move back")
        assert service.wait_idle(timeout_s=5) and Silent.calls == 2
        assert service.reasons[-2:] == ("'move closer': aligner returned no answer",
                                        "'move back': aligner returned no answer")


def test_relative_instruction_without_a_box_applies_to_the_current_goal():
    aligner = SemanticSpatialGoalAligner(memory_bank=None)
    with GoalService(aligner) as service:
        service.submit("keep the person far in the center")
        assert service.wait_idle(timeout_s=5)
        service.submit("a bit to the left")  # no box: starts from (450 cm, 0 deg); "a bit" = 12 deg
        assert service.wait_idle(timeout_s=5)
        assert service.latest().bbox == pytest.approx(polar_to_bbox(450.0, -12.0))


def test_superseded_answer_is_dropped(chat_server):
    chat_server.mode, chat_server.delay_s, chat_server.reply = "slow", 0.4, REPLY
    aligner = SemanticSpatialGoalAligner("openai", memory_bank=None, base_url=chat_server.base_url, timeout_s=5)
    with GoalService(aligner) as service:
        service.submit("get closer", polar_to_bbox(400.0, 0.0))
        time.sleep(0.1)  # the first is now in flight
        service.submit("get closer", polar_to_bbox(500.0, 0.0))
        assert service.wait_idle(timeout_s=5)
        assert "superseded" in service.reasons[0]
        assert service.latest().bbox[3] == pytest.approx(polar_to_bbox(500.0, 0.0)[3] + 0.1)


def test_a_reset_forgets_the_goal_and_drops_the_answer_in_flight_on_the_same_thread(chat_server):
    chat_server.mode, chat_server.delay_s, chat_server.reply = "slow", 0.4, REPLY
    aligner = SemanticSpatialGoalAligner("openai", memory_bank=None, base_url=chat_server.base_url, timeout_s=5)
    first = SemanticSpatialGoalAligner(memory_bank=None).align("keep the person on the left", None)
    with GoalService(aligner, initial=first) as service:
        thread = service._thread
        service.submit("get closer", polar_to_bbox(400.0, 0.0))
        time.sleep(0.1)  # in flight
        service.reset()
        assert service.latest() is None and service.busy  # the old episode's answer is still coming
        assert service.wait_idle(timeout_s=5)
        assert service.latest() is None and service.last_result() is None  # dropped, not adopted
        assert service.reasons == ("'get closer': superseded by a newer instruction or a reset",)
        service.submit("get closer", polar_to_bbox(500.0, 0.0))  # the next episode's, on the same worker
        assert service.wait_idle(timeout_s=5) and service._thread is thread and thread.is_alive()
        assert service.latest().bbox[3] == pytest.approx(polar_to_bbox(500.0, 0.0)[3] + 0.1)
        assert len(chat_server.requests) == 2  # one backend call at a time, each answered
