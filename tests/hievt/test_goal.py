"""The deterministic reasoner: (rho, theta) arithmetic by hand, boxes through the public geometry."""

import pytest

from uc_evt_bench.geometry import bbox_to_polar, polar_to_bbox
from uc_evt_bench.hievt.goal import Component, GoalRange, SpatialMeaning, apply_delta, goal_from_meaning, resolve

GR = GoalRange()
CLOSER = Component("relative", -150.0)
LEFT = Component("absolute", -20.0)


def test_absolute_goal_ignores_where_the_target_is():
    meaning = SpatialMeaning(theta=LEFT)  # "keep the person on the left"
    assert resolve(meaning, (520.0, 12.0), GR) == (350.0, -20.0)
    assert resolve(meaning, None, GR) == (350.0, -20.0)


def test_relative_goal_moves_from_the_current_state():
    assert resolve(SpatialMeaning(rho=CLOSER), (400.0, 10.0), GR) == (250.0, 10.0)  # 400 - 150, bearing kept


def test_combined_instruction_moves_distance_and_sets_side():
    # "get closer and keep him on the left" from (500 cm, 10 deg): 500 - 150 = 350, side -20
    assert resolve(SpatialMeaning(rho=CLOSER, theta=LEFT), (500.0, 10.0), GR) == (350.0, -20.0)


def test_goal_is_clamped_to_the_trained_range():
    assert resolve(SpatialMeaning(rho=CLOSER), (300.0, 0.0), GR) == (200.0, 0.0)  # 150 -> 200
    assert resolve(SpatialMeaning(theta=Component("relative", -20.0)), (300.0, -10.0), GR) == (300.0, -25.0)


def test_closer_gives_a_larger_box_lower_in_the_image():
    current = polar_to_bbox(450.0, 0.0)
    goal, delta = goal_from_meaning(SpatialMeaning(rho=CLOSER), current, GR)
    assert goal == pytest.approx(polar_to_bbox(300.0, 0.0))
    assert delta[2] > 0 and delta[3] > 0 and delta[1] > 0 and delta[0] == pytest.approx(0.0)
    assert bbox_to_polar(goal) == pytest.approx((300.0, 0.0))


def test_left_gives_a_smaller_cx():
    goal, delta = goal_from_meaning(SpatialMeaning(theta=Component("relative", -20.0)), polar_to_bbox(350.0, 0.0), GR)
    assert delta[0] < 0 and bbox_to_polar(goal) == pytest.approx((350.0, -20.0))


def test_apply_delta_refuses_a_box_with_no_size():
    assert apply_delta((0.5, 0.5, 0.1, 0.2), (0.1, 0.0, 0.0, 0.05)) == pytest.approx((0.6, 0.5, 0.1, 0.25))
    with pytest.raises(ValueError, match="no valid box"):
        apply_delta((0.5, 0.5, 0.1, 0.2), (0.0, 0.0, -0.2, 0.0))
