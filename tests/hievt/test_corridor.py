"""The straight-walk test on hand-drawn masks, and the watch's hysteresis over views."""

import numpy as np
import pytest

from uc_evt_bench.hievt.corridor import BlockedWalkWatch, corridor_spans, straight_walk_blocked
from uc_evt_bench.world import categories

OBSTACLE = categories.PALETTE[categories.OBSTACLE]
WALL = categories.PALETTE[categories.WALL]


def _mask(*cells, colour=OBSTACLE):
    mask = np.zeros((64, 64, 3), np.uint8)
    for row, col in cells:
        mask[row, col] = colour
    return mask


# A target straight ahead with its feet at row 0.75: 2.0 m away (camera 1.0 m up, focal 0.5). Row 55 sees the
# floor 0.5 / ((55.5 / 64) - 0.5) = 1.362 m ahead, where the base's 0.30 m half-width spans 0.5 ± 0.110 of the
# width: columns 24-39. Row 40 lies above the feet: behind the target; row 48 holds the feet.
AHEAD = (0.5, 0.5, 0.1, 0.5)


@pytest.mark.parametrize("cell, blocked", [((55, 32), True), ((55, 24), True), ((55, 39), True), ((55, 23), False),
                                           ((55, 40), False), ((40, 32), False), ((48, 32), False)])
def test_structure_on_the_ground_before_the_feet_blocks_the_straight_walk(cell, blocked):
    assert straight_walk_blocked(_mask(cell), AHEAD) is blocked


def test_the_corridor_follows_the_line_to_a_target_off_centre():
    # Feet at row 0.75, centre 0.75: 2.0 m ahead, 1.0 m right. Row 63 sees 1.016 m ahead, where the line is
    # 0.508 m right: columns 38-57 (0.602-0.898 of the width). Straight ahead (column 30) is not on the walk.
    right = (0.75, 0.5, 0.1, 0.5)
    assert straight_walk_blocked(_mask((63, 50)), right)
    assert straight_walk_blocked(_mask((63, 38)), right) and straight_walk_blocked(_mask((63, 57)), right)
    assert not straight_walk_blocked(_mask((63, 37)), right) and not straight_walk_blocked(_mask((63, 58)), right)
    assert not straight_walk_blocked(_mask((63, 30)), right)
    assert straight_walk_blocked(_mask((63, 30)), AHEAD)


def test_the_corridor_runs_from_the_row_below_the_feet_to_the_image_s_bottom():
    spans = corridor_spans(64, AHEAD)
    assert [r for r, _a, _b in spans] == list(range(49, 64))  # the feet's row 0.75 * 64 = 48 is theirs
    assert (55, 24, 40) in spans  # row 55: columns 24-39, as above
    assert corridor_spans(64, (0.5, 0.3, 0.1, 0.3)) == []  # feet above the horizon


def test_walls_count_people_do_not_and_feet_above_the_horizon_block_nothing():
    assert straight_walk_blocked(_mask((55, 32), colour=WALL), AHEAD)
    assert not straight_walk_blocked(_mask((55, 32), colour=categories.PALETTE[categories.PERSON]), AHEAD)
    assert not straight_walk_blocked(_mask((60, 32)), (0.5, 0.3, 0.1, 0.3))  # feet at row 0.45: no ground seen


def test_the_watch_turns_blocked_on_the_second_blocked_view_and_clear_on_the_third_clear_one():
    watch, blocked, clear = BlockedWalkWatch(), _mask((55, 32)), _mask()
    assert [watch.update(blocked, AHEAD), watch.update(blocked, AHEAD)] == [False, True]
    assert watch.update(blocked, None)  # no target in view: the answer stays
    assert [watch.update(clear, AHEAD) for _ in range(3)] == [True, True, False]
    # One blocked view between clear ones neither makes it blocked nor lets the clear count run on.
    assert [watch.update(m, AHEAD) for m in (blocked, clear, blocked, clear, clear)] == [False] * 5
    assert watch.update(blocked, AHEAD) is False and watch.update(blocked, AHEAD) is True
    watch.reset()
    assert not watch.blocked
