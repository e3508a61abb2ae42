"""Bad input keeps the current goal, says why, and never raises."""

import pytest

from uc_evt_bench.geometry import polar_to_bbox

CURRENT = polar_to_bbox(350.0, 5.0)


@pytest.mark.parametrize("instruction, why", [
    ("", "empty instruction"),
    ("   \n\t ", "empty instruction"),
    ("x" * 10_000, "10000 characters"),
    ("把这个人放在左边", "not in English"),
    ("Держи человека слева", "not in English"),
    ("Mantén a la persona a la izquierda", "no spatial directive"),
    ("purple monkey dishwasher", "no spatial directive"),
    ("!!! ??? ...", "no words"),
    (None, "must be text"),
])
def test_bad_instruction_keeps_the_goal(aligner, instruction, why):
    goal = aligner.align(instruction, CURRENT)
    assert not goal.accepted and goal.source == "rejected"
    assert why in goal.reason
    assert goal.bbox == CURRENT and goal.delta == (0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("box", [(0.5, 0.5, 0.1), (0.5, float("nan"), 0.1, 0.2), (0.5, 0.5, 0.1, 0.0), "box"])
def test_bad_current_box_is_refused(aligner, box):
    goal = aligner.align("move closer", box)
    assert not goal.accepted and "current box must be" in goal.reason


def test_category_only_instruction_keeps_the_goal_but_names_the_target(aligner):
    goal = aligner.align("Follow the man in the red shirt", CURRENT)
    assert not goal.accepted and goal.bbox == CURRENT
    assert (goal.category, goal.attributes) == ("person", ("red",))


def test_a_backend_bug_is_a_logged_rejection_not_a_crash(aligner, monkeypatch, caplog):
    monkeypatch.setattr(aligner.backend, "propose", lambda text, box: 1 / 0)
    with caplog.at_level("WARNING", logger="uc_evt_bench.hievt.aligner"):
        goal = aligner.align("move closer", CURRENT)
    assert not goal.accepted and goal.bbox == CURRENT
    assert goal.reason == "embedded backend failed: ZeroDivisionError: division by zero"
    assert [r.getMessage() for r in caplog.records] == ["instruction 'move closer' kept the current goal: "
                                                         f"{goal.reason}"]


def test_an_instruction_without_a_directive_is_rejected_without_a_warning(aligner, caplog):
    with caplog.at_level("WARNING", logger="uc_evt_bench.hievt.aligner"):
        assert not aligner.align("purple monkey dishwasher", CURRENT).accepted
    assert caplog.records == []  # the user's words, not a failure: the reason says it, the log stays quiet
