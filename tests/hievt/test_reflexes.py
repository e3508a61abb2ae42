"""``hievt-search``'s reflexes for a hidden target and a target beyond every goal distance (search.py)."""

import math

import numpy as np
import pytest

from reflex_support import blocked_view_after
from uc_evt_bench.geometry import bbox_to_polar, polar_to_bbox
from uc_evt_bench.hievt.search import HiddenTargetSeek, SearchReflexes, keep_in_range
from uc_evt_bench.world.camera import target_box
from uc_evt_bench.world.categories import PALETTE, WALL

EMPTY = np.zeros((64, 64, 3), np.uint8)
STILL = np.zeros(2, np.float32)


def _target(col0: int, rows: tuple[int, int] = (20, 40), base: np.ndarray = EMPTY) -> np.ndarray:
    """A 4-column white target from ``col0`` over ``rows`` of a 64 × 64 mask."""
    mask = base.copy()
    mask[rows[0]:rows[1], col0:col0 + 4] = 255
    return mask


def _point(mask) -> tuple[float, float]:
    """Where the reflex places the target of ``mask``: tracker frame, metres (x forward, y right)."""
    rho_cm, theta_deg = bbox_to_polar(target_box(mask))
    t = math.radians(theta_deg)
    return rho_cm / 100 * math.cos(t), rho_cm / 100 * math.sin(t)


def test_keep_in_range_drives_forward_only_beyond_the_farthest_goal():
    policy = np.array([-0.8, 0.3], np.float32)
    np.testing.assert_array_equal(keep_in_range(policy, polar_to_bbox(700, 5)), np.float32([1.0, 0.3]))
    np.testing.assert_allclose(keep_in_range(policy, polar_to_bbox(590, 5)), policy)  # within 600 cm: the policy's
    np.testing.assert_array_equal(keep_in_range(policy, None), policy)


def test_keep_in_range_backs_away_from_a_target_nearer_than_150_cm():
    policy = np.array([0.9, -0.4], np.float32)
    # 140 cm at 10° (the box's height gives the distance): full speed back, the policy's turn kept
    np.testing.assert_array_equal(keep_in_range(policy, polar_to_bbox(140, 10)), np.float32([-1.0, -0.4]))
    np.testing.assert_allclose(keep_in_range(policy, polar_to_bbox(160, 10)), policy)  # 160 cm: the policy's
    # the same person cut to half its height by an occluder reads as 320 cm: left to the policy
    cx, cy, w, h = polar_to_bbox(140, 10)
    np.testing.assert_allclose(keep_in_range(policy, (cx, cy - h / 4, w, h / 2)), policy)


def test_a_hidden_target_is_walked_to_then_past_along_its_heading():
    seek = HiddenTargetSeek()
    frames = [_target(30 + k) for k in range(5)]  # walking right across the view, a column a frame
    for mask in frames:
        assert seek.action(mask, exited=False) is None  # seen: the policy acts
        seek.moved(mask, STILL)
    last, first = _point(frames[-1]), _point(frames[0])
    action = seek.action(EMPTY, exited=False)
    bearing = math.degrees(math.atan2(last[1], last[0]))
    assert 0 < bearing < 20  # ahead, a little right: full speed, turning at bearing / 3° per step
    np.testing.assert_allclose(action, [1.0, min(1.0, bearing / 3.0)], rtol=1e-6)
    heading = np.subtract(last, first) / math.dist(last, first)
    np.testing.assert_allclose(seek.waypoints[1], np.add(last, 1.5 * heading), rtol=1e-9)
    for _ in range(10):  # 1 m straight ahead (an empty view carries no evidence of being blocked)
        seek.moved(EMPTY, np.array([1.0, 0.0], np.float32))
    np.testing.assert_allclose(seek.waypoints[0], (last[0] - 1.0, last[1]), atol=1e-9)
    seek.moved(EMPTY, np.array([0.0, 1.0], np.float32))  # a full-rate right turn, 3°: the point swings left
    x, y = last[0] - 1.0, last[1]
    c, s = math.cos(math.radians(3)), math.sin(math.radians(3))
    np.testing.assert_allclose(seek.waypoints[0], (c * x + s * y, -s * x + c * y), atol=1e-9)


def test_a_blocked_forward_move_is_undone_and_three_give_up():
    wall = EMPTY.copy()
    wall[40:64] = (120, 120, 120)  # 37 % of the view: a view that would change if the tracker moved
    seek = HiddenTargetSeek()
    seek.action(_target(40, base=wall), exited=False)
    seek.moved(_target(40, base=wall), STILL)
    assert seek.action(wall, exited=False) is not None
    before = seek.waypoints[0]
    for k in range(3):
        seek.moved(wall, np.array([1.0, 0.0], np.float32))
        reflex = seek.action(wall, exited=False)  # the same view again: the 10 cm were not driven
        np.testing.assert_allclose(seek.waypoints[0] if seek.waypoints else before, before, atol=1e-9)
        assert (reflex is None) == (k == 2)


def test_a_box_cut_off_by_an_occluder_does_not_throw_the_target_far_away():
    seek = HiddenTargetSeek()
    seek.action(_target(30), exited=False)
    seek.moved(_target(30), STILL)
    near = math.hypot(*seek.seen[-1])
    seek.action(_target(30, rows=(20, 24)), exited=False)  # the head alone: its height says ~5x as far
    assert bbox_to_polar(target_box(_target(30, rows=(20, 24))))[0] / 100 > near + 1.0
    assert math.hypot(*seek.seen[-1]) == pytest.approx(near + HiddenTargetSeek.MAX_RECEDE_M)


def test_a_target_that_left_through_a_side_is_the_exit_searchs():
    reflexes = SearchReflexes()
    policy = np.array([0.5, 0.0], np.float32)
    np.testing.assert_array_equal(reflexes.act(_target(58), policy), policy)  # seen at the right edge
    np.testing.assert_array_equal(reflexes.act(EMPTY, policy), [-1.0, 1.0])  # back away turning right
    reflexes.reset()
    reflexes.act(_target(30), policy)
    assert not np.array_equal(reflexes.act(EMPTY, policy), policy)  # hidden mid-image: walked to


def test_a_forward_move_that_only_turned_the_view_was_blocked_too():
    wall = EMPTY.copy()
    wall[:, 20:44] = PALETTE[WALL]
    seek = HiddenTargetSeek()
    seek.action(_target(50, base=wall), exited=False)
    seek.moved(_target(50, base=wall), STILL)
    view = wall
    assert seek.action(view, exited=False) is not None
    before = seek.waypoints[0]
    turn = np.array([1.0, 1.0], np.float32)  # forward, turning right 3°
    seek.moved(view, turn)
    view = blocked_view_after(view, 3.0)
    seek.action(view, exited=False)  # the view only turned: the 10 cm were not driven, the 3° were
    c, s = math.cos(math.radians(3.0)), math.sin(math.radians(3.0))
    expected = (c * before[0] + s * before[1], -s * before[0] + c * before[1])
    np.testing.assert_allclose(seek.waypoints[0], expected, atol=1e-9)
    assert seek.stuck == 1
