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
