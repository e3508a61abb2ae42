"""The mask map on hand-drawn masks: where a view puts obstacles and free floor, the dead reckoning's slide, and
the map's shift."""

import math

import numpy as np
import pytest

from uc_evt_bench.hievt.maskmap import MaskMap
from uc_evt_bench.world import categories

WALL = categories.PALETTE[categories.WALL]
VEHICLE = categories.PALETTE[categories.VEHICLE]
PERSON = categories.PALETTE[categories.PERSON]


def _view(rows, colour=WALL, cols=slice(None)):
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[rows, cols] = colour
    return mask


# The tracker starts at (15, 15) facing +x. Row r of a 64-pixel view sees the floor 0.5 / ((r + 0.5) / 64 - 0.5) m
# ahead (camera 1.0 m up, focal 0.5): row 48 1.939 m, row 49 1.829 m, row 63 (the bottom) 1.016 m. Column 31 looks
# 0.0156 m to the left per metre ahead: its cells have j = 150.
def test_a_wall_s_foot_is_an_obstacle_and_the_floor_in_front_of_it_is_free():
    m = MaskMap()
    m.observe(_view(slice(30, 49)))  # a wall across the view, its foot in row 48
    column = m.score[:, 150]
    assert column[169] == 4  # the foot, 1.939 + 0.05 m ahead: x = 16.989
    assert (column[160:169] == -1).all()  # the floor seen, 1.016 to 1.829 m ahead, once each
    assert column[159] == 0 and column[170:].max() == 0  # nearer than the bottom row; behind the wall: unseen
    m.observe(_view(slice(30, 49)))
    assert column[169] == 8 and column[165] == -2


def test_what_stands_in_the_bottom_row_and_what_hides_the_wall_are_not_mapped():
    m = MaskMap()
    m.observe(_view(slice(40, 64)))  # a wall down to the bottom row: nearer than 1.016 m, depth unknown
    assert not m.score.any()
    view = _view(slice(30, 49))
    view[44:53] = PERSON  # a person standing before the wall's foot, down to row 52 (1.561 m)
    m.observe(view)
    column = m.score[:, 150]
    assert column.max() == 0  # no foot: the person hides it
    assert (column[160:166] == -1).all() and column[166] == 0  # free up to the person: 1.016-1.516 m ahead


def test_a_vehicle_blocks_for_the_current_view_only():
    m = MaskMap()
    m.observe(_view(slice(30, 49), colour=VEHICLE))
    assert not (m.score > 0).any()
    assert m.cars[169:180, 150].all() and not m.cars[168, 150] and not m.cars[180, 150]  # 1.94-2.94 m ahead
    assert m.blocked()[175, 150]
    m.observe(_view(slice(0, 0)))
    assert not m.cars.any()


def test_evidence_fades_by_one_count_a_second():
    m = MaskMap()
    m.score[100, 100], m.score[101, 101] = 3, -2
    for _ in range(10):
        m.observe(_view(slice(0, 0)))
    assert (m.score[100, 100], m.score[101, 101]) == (2, -1)


def test_dead_reckoning_turns_then_moves_and_slides_off_a_mapped_obstacle_as_the_base_does():
    m = MaskMap()
    m.moved(np.array([1.0, 1.0]))  # 3 degrees right, then 0.1 m
    assert m.yaw == pytest.approx(-math.radians(3))
    assert (m.x, m.y) == pytest.approx((15 + 0.1 * math.cos(m.yaw), 15 + 0.1 * math.sin(m.yaw)))
    m.reset()
    # An obstacle at (15.35, 14.65), ahead on the right: the straight move to (15.1, 15.0) comes 0.430 m near it,
    # within 0.45 m; the first slide tried, 15 degrees left by 0.1·cos 15°, ends at (15.0933, 15.0250), 0.4544 m off.
    m.score[153, 146] = 5
    m.moved(np.array([1.0, 0.0]))
    assert (m.x, m.y) == pytest.approx((15 + 0.1 * math.cos(math.radians(15)) ** 2,
                                        15 + 0.1 * math.cos(math.radians(15)) * math.sin(math.radians(15))))
    m.reset()
    m.score[154, 150] = 5  # straight ahead, 0.45 m: every slide ends within 0.45 m of it, the base stays
    m.moved(np.array([1.0, 0.0]))
    assert (m.x, m.y) == (15.0, 15.0)


def test_the_map_shifts_by_whole_cells_to_keep_the_tracker_near_its_middle():
    m, moves = MaskMap(), []
    m.on_shift.append(lambda dx, dy: moves.append((dx, dy)))
    m.score[240, 150] = 7
    m.x = 22.95  # 7.95 m ahead of the middle: no shift yet
    m.moved(np.array([1.0, 0.0]))  # to 23.05: 8.05 m, shifted by round(80.5) = 80 cells, 8.0 m
    assert moves == [pytest.approx((8.0, 0.0))]
    assert m.x == pytest.approx(15.05) and m.score[160, 150] == 7 and m.score[240, 150] == 0
