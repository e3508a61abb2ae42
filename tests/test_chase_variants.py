"""scripts/chase_variants.py, session 31's variants of the map chase (not shipped), on hand-drawn masks."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from uc_evt_bench.world import categories
from uc_evt_bench.world.camera import target_box

_SPEC = importlib.util.spec_from_file_location("chase_variants",
                                               Path(__file__).parents[1] / "scripts" / "chase_variants.py")
variants = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(variants)


def _behind_a_low_wall(height_px: int) -> np.ndarray:
    """A target straight ahead, its box ``height_px`` tall (56 / height metres away), behind a low wall whose foot
    is 1.31 m ahead: the corridor test says blocked, and the shipped chase goes round from the second view."""
    view = np.zeros((64, 64, 3), np.uint8)
    view[44 - height_px:44, 30:34] = 255
    view[50:57, 20:45] = categories.PALETTE[categories.WALL]
    return view


def _second_view_action(chase, view):
    box = target_box(view)
    chase.action_for(view, box, 300.0, 0.0)
    return chase.action_for(view, box, 300.0, 0.0)


def test_the_near_target_variant_leaves_a_whole_box_within_4_m_to_the_policy():
    far, near = _behind_a_low_wall(12), _behind_a_low_wall(19)  # 4.67 m and 2.95 m
    assert _second_view_action(variants.FarOnlyWhileSeenChase(), far) is not None
    chase = variants.FarOnlyWhileSeenChase()
    assert _second_view_action(chase, near) is None and chase.oracle.chasing
    assert _second_view_action(variants.MapChase(), near) is not None  # the shipped chase drives there


def test_the_hidden_only_variant_leaves_every_whole_box_to_the_policy():
    chase = variants.HiddenOnlyChase()
    assert _second_view_action(chase, _behind_a_low_wall(12)) is None and chase.oracle.chasing


def test_where_the_target_stood_is_free_within_half_a_metre_and_scrolls_with_the_map():
    walked = variants.WalkedMaskMap()
    walked.score[100:200, 100:200] = 5  # all obstacle
    walked.stood(15.05, 15.05)  # the middle of cell (150, 150)
    # The lattice points within 5 cells: 81, less the 8 at (±3, ±4) and (±4, ±3), where (0.3 m)² + (0.4 m)² rounds
    # above (0.5 m)² in floating point (as in the runs the docs report).
    assert 10_000 - walked.blocked()[100:200, 100:200].sum() == 73
    assert not walked.blocked()[155, 150] and walked.blocked()[156, 150]
    walked.x = 15.0 + 8.12  # past RECENTRE_M (8 m) from the middle: the map scrolls by round(81.2) = 81 cells
    walked._recentre()
    assert walked.walked[150 - 81, 150] and walked.walked.sum() == 73
    assert walked.x == pytest.approx(15.02)


def test_the_no_phantom_variant_leaves_a_hidden_target_believed_at_arms_length_to_the_other_reflexes():
    view = _behind_a_low_wall(12)
    hidden = view.copy()
    hidden[32:44, 30:34] = 0  # the target gone from the view
    for chase, drives in ((variants.MapChase(), True), (variants.NoPhantomChase(), False)):
        assert _second_view_action(chase, view) is not None  # going round the wall
        chase.target_xy = chase.map.to_map(1.0, 0.0)  # believed 1 m straight ahead, yet not in the mask
        action = chase.action_for(hidden, None, 300.0, 0.0)
        # the shipped chase's oracle stands there, turned to where it believes the target is
        assert (action is not None) == drives
        if drives:
            assert action[0] == 0.0


def test_the_band_snapping_planner_leaves_an_end_the_map_blocks_where_it_is():
    from uc_evt_bench.world.navigation import OccupancyGrid

    blocked = np.zeros((40, 40), bool)
    blocked[20, :30] = True  # a wall in cell column 20 for y < 3.0 m (0.1 m cells)
    planner = variants.BandSnappingPathPlanner(OccupancyGrid((0.0, 0.0), 0.1, blocked, np.zeros((40, 40))), 0.3)
    assert planner.free_end((17, 10)) == (16, 10)  # 0.3 m from the wall: in the band, snapped as before
    assert planner.free_end((20, 10)) == (20, 10)  # on the wall itself: left, so no path from there
    assert planner.plan((2.05, 1.05), (2.55, 1.05)) is None


def test_the_small_detour_variant_leaves_a_way_round_within_1_m_of_the_straight_line_to_the_policy():
    narrow = _behind_a_low_wall(12)  # the wall 1.0 m wide, 1.31 m ahead: the way round keeps within 0.85 m
    wide = narrow.copy()
    wide[50:57, 10:54] = categories.PALETTE[categories.WALL]  # 1.8 m wide: its way round passes 1.35 m off
    chase = variants.SmallDetourChase()
    assert _second_view_action(chase, narrow) is None and not chase.oracle.chasing and not chase.oracle.path
    assert _second_view_action(variants.MapChase(), narrow) is not None
    assert _second_view_action(variants.SmallDetourChase(), wide) is not None


def _target(bottom_px: int, height_px: int) -> np.ndarray:
    """A target straight ahead on a 64-pixel view, its box rows [bottom - height, bottom)."""
    view = np.zeros((64, 64, 3), np.uint8)
    view[bottom_px - height_px:bottom_px, 30:34] = 255
    return view


def test_the_target_s_box_says_how_far_its_ground_lies_below_the_camera():
    ground = variants.TargetGround()
    low = _target(50, 14)  # 14 px tall: 0.5 · 1.75 · 64 / 14 = 4.0 m away; its feet 18 px below the horizon
    assert ground.update(low, target_box(low)) == pytest.approx(1.75 * 18 / 14)  # 2.25 m: 1.25 m below the base
    level = _target(41, 14)  # 1.75 · 9 / 14 = 1.125 m, within 0.25 m of the level 1.0 m
    assert ground.update(level, target_box(level)) == pytest.approx(1.75 * 13.5 / 14)  # the median of the two
    ground.update(level, target_box(level))
    assert ground.update(None, None) == 1.0  # the median of 2.25 and two 1.125: 1.125, level
    ground.reset()
    hidden_feet = low.copy()
    hidden_feet[50:56, 20:45] = categories.PALETTE[categories.OBSTACLE]  # a low obstacle right below the box
    far = _target(40, 4)  # 14 m away
    assert ground.update(hidden_feet, target_box(hidden_feet)) == 1.0
    assert ground.update(far, target_box(far)) == 1.0 and not ground.readings


def test_the_ground_chase_reads_its_view_at_the_target_s_ground():
    chase, view = variants.GroundChase(), _target(50, 14)
    view[30:56, 0:20] = categories.PALETTE[categories.WALL]  # a wall on the left, its foot in row 55
    chase.action_for(view, target_box(view), 300.0, 0.0)
    assert chase.map.camera_height_m == pytest.approx(2.25)
    # column 10 looks 0.672 m to the left per metre ahead: the foot 3.114 m ahead, 2.092 m left, at map cell
    # (181, 170), where the level reading would put it 1.412 m ahead, 0.949 m left: (164, 159)
    assert chase.map.score[181, 170] == 4 and chase.map.score[164, 159] == 0
    chase.reset()
    assert chase.map.camera_height_m == 1.0 and not chase.ground.readings


def _beside_a_wall(top_row: int, colour=categories.PALETTE[categories.WALL]) -> np.ndarray:
    """``_behind_a_low_wall`` with a wall to the left of the target whose top is at ``top_row``: at row 50 (1.73 m
    ahead) the corridor spans columns 26-37, so columns 20-29 of it stand on the straight walk."""
    view = _behind_a_low_wall(12)
    view[top_row:57, 20:30] = colour
    return view


def test_structure_on_the_straight_walk_is_tall_only_where_its_run_passes_the_horizon():
    tall = variants.tall_structure_on_walk
    assert not tall(_behind_a_low_wall(12), target_box(_behind_a_low_wall(12)))  # the wall's top at row 50
    low, tall_view = _beside_a_wall(32), _beside_a_wall(31)  # row 31's centre, 31.5 / 64, lies above the horizon
    assert not tall(low, target_box(low)) and tall(tall_view, target_box(tall_view))
    broken = _beside_a_wall(31)
    broken[40, 20:30] = categories.PALETTE[categories.OBSTACLE]  # a lower thing in front of a taller one
    assert not tall(broken, target_box(broken))
    floating = _behind_a_low_wall(12)
    floating[20:40, 20:30] = categories.PALETTE[categories.WALL]  # tall, but behind floor: not on the walk
    assert not tall(floating, target_box(floating))


def test_the_tall_block_variant_goes_round_only_what_rises_above_the_camera():
    low, tall_view = _behind_a_low_wall(12), _beside_a_wall(31)
    chase = variants.TallBlockChase()
    assert _second_view_action(chase, low) is None and not chase.watch.blocked
    assert _second_view_action(variants.MapChase(), low) is not None  # the shipped chase goes round it
    assert _second_view_action(variants.TallBlockChase(), tall_view) is not None


def test_the_slow_fade_maps_forget_a_count_every_3_s_or_never():
    slow, never = variants.SlowFadeMap(), variants.NoFadeMap()
    empty = np.zeros((64, 64, 3), np.uint8)  # nothing in view: only the fade changes a cell behind the tracker
    for m in (slow, never):
        m.score[100, 100] = 3
    for view in range(1, 61):
        slow.observe(empty)
        never.observe(empty)
        if view in (29, 30, 60):
            assert slow.score[100, 100] == {29: 3, 30: 2, 60: 1}[view]
    assert never.score[100, 100] == 3


def test_a_car_is_read_at_its_body_s_height_and_mapped_as_an_obstacle_only_by_cars_mapped():
    view = np.zeros((64, 64, 3), np.uint8)
    view[40:48, 24:40] = categories.PALETTE[categories.VEHICLE]  # lowest row 47: the level floor's 2.0 m
    level, mapped, depth_only = variants.MaskMap(), variants.CarsMappedMap(), variants.CarDepthMap()
    for m in (level, mapped, depth_only):
        m.observe(view)
    # row 47's centre is 15.5 px below the horizon: 32 / 15.5 = 2.065 m on a level floor, 0.85 of it for a body
    # 0.15 m up: 1.755 m. The block starts at the first cell the face falls in, straight ahead (cell row 150).
    assert level.cars[150 + 20, 150] and not level.cars[150 + 17, 150]
    assert mapped.cars[150 + 17, 150] and not mapped.cars[150 + 16, 150]
    # the floor between the body's 1.755 m and 2.065 m stays uncleared; the level reading clears it
    assert level.score[150 + 18, 150] < 0 and depth_only.score[150 + 18, 150] == 0
    assert mapped.score[150 + 18, 150] == variants.MaskMap.FOOT and depth_only.score[150 + 17, 150] <= 0
    assert not (level.score > 0).any() and not (depth_only.score > 0).any()
