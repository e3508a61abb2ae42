"""The bbox-PID baseline's parts with hand-worked numbers, and the baselines on short episodes."""

import numpy as np
import pytest

from baselines.bbox_pid import BBoxPID, InstructionGoal, goal_box_px, goal_from_words, target_box_px
from baselines.random_agent import RandomAgent
from uc_evt_bench.geometry import PERSON_WIDTH_M
from uc_evt_bench.task.goals import EVALUATION_GOALS, Goal
from uc_evt_bench.task.instructions import load_instructions


@pytest.mark.parametrize("current", [None, *EVALUATION_GOALS, Goal(600, 25), Goal(200, -25)])
def test_word_rules_reproduce_every_row_of_table_4(current):
    for ins in load_instructions():
        expected = ins.apply(current or Goal(350, 0))
        assert goal_from_words(ins.text, current) == expected, ins.text


def test_unknown_words_keep_the_goal():
    assert goal_from_words("Do a little dance.", Goal(450, 0)) == Goal(450, 0)


def test_a_relative_instruction_moves_the_goal_once_while_it_is_shown():
    goal = InstructionGoal()
    assert goal("Keep the person in the close center.") == Goal(200, 0)
    assert goal("Move further away.") == Goal(350, 0)  # 200 + 150 cm
    assert goal("Move further away.") == Goal(350, 0)  # the same instruction on the next step: not 500
    assert InstructionGoal()("Move further away.") == Goal(500, 0)  # from the neutral 350 cm, with no goal yet


def test_target_box_from_white_pixels_only():
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[10:30, 40:44] = 255  # target: columns 40..43, rows 10..29 -> centre x 42, area 4 * 20
    mask[0:5, 0:5] = (200, 200, 255)  # another category, not white
    assert target_box_px(mask) == (42.0, 80.0)
    assert target_box_px(np.zeros((64, 64, 3), np.uint8)) is None


def test_goal_box_at_350_cm_straight_ahead():
    # Focal 0.5: w = 0.5 * width / 3.5 m, h = 0.5 * (0.75 + 1.0) / 3.5 = 0.25; area = w * h * 64² px².
    x, area = goal_box_px(Goal(350, 0), 64)
    assert x == pytest.approx(32.0)
    assert area == pytest.approx(0.5 * PERSON_WIDTH_M / 3.5 * 0.25 * 4096)  # 77.5 px² for the 0.53 m person


def test_controller_signs():
    agent = BBoxPID()
    agent.reset()
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[30:34, 50:52] = 255  # a small box right of centre: too far and too far right of the goal
    linear, angular = agent.act({"mask": mask, "instruction": "Keep the person in the close center."})
    assert linear > 0 and angular > 0
    linear, angular = agent.act({"mask": np.zeros_like(mask), "instruction": "Keep the person in the close center."})
    assert linear == 0 and angular > 0  # lost: stop and turn to where it was last seen (right)


def test_random_agent_is_reproducible_per_seed():
    a, b = RandomAgent(), RandomAgent()
    a.reset(seed=3)
    b.reset(seed=3)
    obs = {"mask": np.zeros((64, 64, 3), np.uint8), "instruction": "x"}
    assert np.array_equal(a.act(obs), b.act(obs))
