"""``hievt-search``'s wall slide: three still views after forward commands, then 1.5 s of turning drive."""

import numpy as np
import pytest

from reflex_support import blocked_view_after
from uc_evt_bench.geometry import bbox_to_polar
from uc_evt_bench.hievt.search import ProgressTest, SearchReflexes, WallSlide, nearer_free_side, turn_command_deg
from uc_evt_bench.world.camera import target_box
from uc_evt_bench.world.categories import OBSTACLE, PALETTE, WALL

AHEAD = np.array([1.0, 0.0], np.float32)
WALL_VIEW = np.zeros((64, 64, 3), np.uint8)
WALL_VIEW[:, 20:44] = PALETTE[WALL]  # a wall face across the middle of the view


def _shifted_wall(k: int) -> np.ndarray:
    """The wall face grown by 2 columns a side per step: a tracker that is getting nearer."""
    view = np.zeros_like(WALL_VIEW)
    view[:, max(0, 20 - 2 * k):min(64, 44 + 2 * k)] = PALETTE[WALL]
    return view


def _turned(mask: np.ndarray, action: np.ndarray) -> np.ndarray:
    """What a blocked tracker sees after ``action``."""
    return blocked_view_after(mask, turn_command_deg(action))


def _drive(slide: WallSlide, views, side=1.0, target=None):
    """Forward commands whenever the slide leaves the step to the policy; the slide's actions."""
    actions = []
    for view in views:
        action = slide.action_for(view, target, side)
        actions.append(action)
        slide.moved(view, AHEAD if action is None else action)
    return actions


def test_three_still_views_after_forward_commands_start_a_slide_towards_the_side():
    slide = WallSlide()
    actions = _drive(slide, [WALL_VIEW] * 20, side=-1.0)  # the target out of the mask
    # the 1st view has no command before it; the 2nd, 3rd and 4th are still: the 4th starts the slide
    assert all(a is None for a in actions[:3])
    assert all(a is not None and a.tolist() == [1.0, -1.0] for a in actions[3:18])  # 15 steps
    # the slide turns 3° a step, and these views do not turn with it: not a blocked view, so the count
    # restarts after the slide, and one still view is not three
    assert actions[18] is None
    assert actions[19] is None


def test_a_view_that_changes_never_starts_one():
    assert all(a is None for a in _drive(WallSlide(), [_shifted_wall(k) for k in range(10)]))


def test_a_still_view_of_floor_and_sky_says_nothing():
    assert all(a is None for a in _drive(WallSlide(), [np.zeros_like(WALL_VIEW)] * 10))


def test_standing_still_is_not_being_blocked():
    slide = WallSlide()
    for _ in range(10):
        assert slide.action_for(WALL_VIEW, None, 1.0) is None
        slide.moved(WALL_VIEW, np.zeros(2, np.float32))


def test_by_default_a_visible_target_within_the_goal_distances_is_left_to_the_policy():
    view = WALL_VIEW.copy()
    view[20:44, 50:54] = 255  # the target, right of the wall: a 24-row box, 275 cm away
    box = target_box(view)
    assert bbox_to_polar(box)[0] == pytest.approx(275.2, abs=0.1)
    assert all(a is None for a in _drive(WallSlide(), [view] * 10, target=box))
    assert _drive(WallSlide(hidden_only=False), [view] * 10, target=box)[3] is not None


def test_a_target_seen_beyond_the_farthest_goal_is_slid_to_after_six_still_views():
    view = WALL_VIEW.copy()
    view[30:40, 50:54] = 255  # a 10-row box: 660 cm, beyond the 600 cm goal, over a low wall that holds us
    box = target_box(view)
    assert bbox_to_polar(box)[0] == pytest.approx(660.4, abs=0.1)
    actions = _drive(WallSlide(), [view] * 8, target=box)
    # Views 2-7 follow forward commands and are still; the slide starts on the sixth of them, not the third.
    assert [a is None for a in actions] == [True] * 6 + [False] * 2
    np.testing.assert_array_equal(actions[6], [1.0, 1.0])


def test_the_reflexes_slide_towards_the_side_the_target_was_last_seen_on():
    reflexes = SearchReflexes()
    seen = WALL_VIEW.copy()
    seen[30:40, 14:18] = 255  # the target, 27° left (clear of the image's edge band), then behind the wall
    reflexes.act(seen, AHEAD)
    view, actions = WALL_VIEW, []
    for _ in range(4):
        actions.append(reflexes.act(view, AHEAD))
        view = _turned(view, actions[-1])
    # the hidden-target seek turns left at full rate and drives at half speed towards where it was seen
    # (27° off); the blocked tracker's views only turn, and the third such view starts the slide, to the left
    assert [a.tolist() for a in actions[:2]] == [[0.5, -1.0], [0.5, -1.0]]
    assert actions[2].tolist() == actions[3].tolist() == [1.0, -1.0]


def test_the_slide_can_be_left_out():
    # no target ever seen, AGAP driving into a wall: the default slides from the 4th step, without it AGAP
    # keeps its action
    reflexes = SearchReflexes(wall_slide=False)
    default = SearchReflexes()
    with_slide = [default.act(WALL_VIEW, AHEAD).tolist() for _ in range(6)]
    without = [reflexes.act(WALL_VIEW, AHEAD).tolist() for _ in range(6)]
    assert with_slide == [[1.0, 0.0]] * 3 + [[1.0, 1.0]] * 3  # side +1: nothing seen, so the default
    assert without == [[1.0, 0.0]] * 6


def _held_view(target_rows: int, obstacle_cols=(20, 44), target_cols=(30, 34)) -> np.ndarray:
    """A low obstacle across the bottom of the view (rows 48-63) and the target standing above it: its box is
    ``target_rows`` tall, from row 20. Box distance 0.5 * 1.75 m / (rows / 64): 14 rows 400 cm, 12 rows 467 cm,
    13 rows 431 cm."""
    view = np.zeros((64, 64, 3), np.uint8)
    view[48:, obstacle_cols[0]:obstacle_cols[1]] = PALETTE[OBSTACLE]
    view[20:20 + target_rows, target_cols[0]:target_cols[1]] = 255
    return view


def _feed(test: ProgressTest, views, forward=1.0):
    for view in views:
        test.record(view, target_box(view), np.array([forward, 0.0], np.float32))


def test_full_forward_at_a_receding_target_over_an_obstacle_close_ahead_makes_no_headway():
    test = ProgressTest()
    _feed(test, [_held_view(14)] * 10 + [_held_view(12)] * 9)
    assert not test.no_headway(_held_view(12))  # 19 steps: the window is 20
    _feed(test, [_held_view(12)])
    assert test.no_headway(_held_view(12))  # median 400 cm, then 467: grown by 67 cm


@pytest.mark.parametrize("case", ["grown 31 cm", "one command at 0.8", "no obstacle on one step", "30° off",
                                  "seen on 15 steps"])
def test_progress_is_only_missing_when_every_condition_holds(case):
    far = _held_view(13) if case == "grown 31 cm" else _held_view(12)
    views = [_held_view(14)] * 10 + [far] * 10
    if case == "no obstacle on one step":
        views[7] = _held_view(14, obstacle_cols=(0, 0))
    if case == "30° off":  # column 50.5: atan(18.5 / 32) = 30°
        views[3] = _held_view(14, target_cols=(49, 52))
    if case == "seen on 15 steps":
        views[:5] = [_held_view(0)] * 5
        views[5:10] = [_held_view(14)] * 5
    test = ProgressTest()
    _feed(test, views[:-1])
    _feed(test, views[-1:], forward=0.8 if case == "one command at 0.8" else 1.0)
    assert not test.no_headway(views[-1])


def test_the_free_side_is_where_the_obstacle_ends_nearer_the_middle():
    view = np.zeros((64, 64, 3), np.uint8)
    view[63, 20:41] = PALETTE[OBSTACLE]  # free at column 19 (12 left of the middle) and 41 (9 right of it)
    assert nearer_free_side(view, -1.0) == 1.0
    view[63, 41:] = PALETTE[OBSTACLE]  # now it runs off the right edge
    assert nearer_free_side(view, 1.0) == -1.0
    view[63, :] = PALETTE[OBSTACLE]
    assert nearer_free_side(view, 1.0) == 1.0 and nearer_free_side(view, -1.0) == -1.0  # no end: the fallback


def test_a_slide_without_headway_starts_at_once_towards_the_free_side():
    slide = WallSlide(progress_test=ProgressTest())
    views = [_held_view(14)] * 10 + [_held_view(12)] * 10
    for view in views:  # the target in view and near, so still views alone would never start the slide
        assert slide.action_for(view, target_box(view), 1.0) is None
        slide.moved(view, AHEAD)
    # the obstacle spans columns 20-43: free at 19 (12 left of the middle) and 44 (12 right): the fallback, +1
    np.testing.assert_array_equal(slide.action_for(views[-1], target_box(views[-1]), 1.0), [1.0, 1.0])
    shifted = _held_view(12, obstacle_cols=(24, 48))  # free at 23 (8 left) and 48 (16 right): left
    slide = WallSlide(progress_test=ProgressTest())
    for view in views[:-1] + [shifted]:
        slide.action_for(view, target_box(view), 1.0)
        slide.moved(view, AHEAD)
    np.testing.assert_array_equal(slide.action_for(shifted, target_box(shifted), 1.0), [1.0, -1.0])
