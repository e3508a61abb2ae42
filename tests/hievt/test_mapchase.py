"""The map chase on hand-drawn masks: it leaves a clear walk to the policy, goes round a block the mask shows,
and carries a hidden target on; and the agent over it runs a real episode."""

import numpy as np
import pytest

from uc_evt_bench.hievt.mapchase import MapChase, feet_hidden, polar_from_box
from uc_evt_bench.world import categories
from uc_evt_bench.world.camera import target_box


def _target_view(height_px: int) -> np.ndarray:
    """An empty floor with a target straight ahead, its box ``height_px`` tall: the reference person (1.75 m) at
    0.5 · 1.75 · 64 / height = 56 / height metres."""
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[44 - height_px:44, 30:34] = 255
    return mask


def test_a_clear_walk_is_left_to_the_policy():
    chase, view = MapChase(), _target_view(28)  # 2.0 m ahead
    assert [chase.action_for(view, target_box(view), 300.0, 0.0) for _ in range(3)] == [None] * 3
    assert list(chase.oracle.trail) == [pytest.approx((17.0, 15.0))] * 3  # the tracker stands at (15, 15)


def test_a_low_wall_on_the_straight_walk_is_gone_round_from_the_second_view():
    # A target 56 / 19 = 2.95 m ahead (feet at row 44) behind a low wall across columns 20-44, its foot in row 56
    # (1.31 m ahead, 0.47 m left to 0.51 m right): on the corridor to the feet, and on the map, two counts of +4.
    chase, view = MapChase(), _target_view(19)
    view[50:57, 20:45] = categories.PALETTE[categories.WALL]
    box = target_box(view)
    assert chase.action_for(view, box, 300.0, 0.0) is None  # one blocked view: not yet
    action = chase.action_for(view, box, 300.0, 0.0)
    assert chase.map.score[163, 150] == 8 and chase.oracle.chasing
    first = chase.oracle.path[0]
    assert abs(first[1] - 15.0) > 0.5  # the way leads round an end of the wall, not through it
    assert action is not None and abs(action[1]) > 0.5  # turning towards it


def test_a_hidden_target_is_carried_on_at_its_last_velocity_for_3_s():
    chase = MapChase()
    for height in range(28, 18, -1):  # walking straight away: 56 / 28 = 2.0 m ... 56 / 19 = 2.947 m ahead
        view = _target_view(height)
        chase.action_for(view, target_box(view), 300.0, 0.0)
    last, velocity = 15 + 56 / 19, (56 / 19 - 2.0) / 9  # 0.1053 m a step over the 9 steps seen
    assert chase.target_xy == pytest.approx((last, 15.0))
    empty = np.zeros((64, 64, 3), np.uint8)
    for _ in range(30):
        chase.action_for(empty, None, 300.0, 0.0)
    assert chase.target_xy == pytest.approx((last + 30 * velocity, 15.0))  # 3 s on: 21.105
    chase.action_for(empty, None, 300.0, 0.0)
    assert chase.target_xy == pytest.approx((last + 30 * velocity, 15.0))  # and no farther


def test_the_map_search_agent_plays_a_real_episode_the_same_way_twice():
    from uc_evt_bench.runner.episode import make_env, run_episode
    from uc_evt_bench.runner.loading import build, resolve
    from uc_evt_bench.runner.protocols import make_jobs

    job = make_jobs("main", "ParkingLot", 1, seed=1_000_007, env_kwargs=(("max_steps", 80),))[0]
    first, second = (run_episode(build(resolve("hievt-search-map")), "hievt-search-map", make_env(job), job)
                     for _ in range(2))
    assert first["length"] == second["length"] and first["return"] == second["return"]


def test_what_the_chase_keeps_in_the_map_s_frame_moves_with_the_map_when_it_recentres():
    chase = MapChase()
    oracle = chase.oracle
    chase.target_xy = (20.0, 15.0)
    chase.seen.extend([(1, (19.0, 15.0)), (2, (20.0, 15.0))])
    oracle.path, oracle.last_xy = [(20.0, 15.0), (5.0, 15.0)], (16.0, 15.0)
    oracle.trail.extend([(3.0, 15.0), (16.0, 15.0)])
    chase.map.x = 23.4  # facing east (+x), 8.4 m from the 30 m map's middle
    chase.map.moved(np.array([1.0, 0.0]))  # 0.1 m on: 8.5 m out, past the 8 m allowed, so the map shifts 85 cells
    assert (chase.map.x, chase.map.y) == pytest.approx((15.0, 15.0))
    assert chase.target_xy == pytest.approx((11.5, 15.0))
    assert [xy for _, xy in chase.seen] == [pytest.approx((10.5, 15.0)), pytest.approx((11.5, 15.0))]
    assert oracle.path == [pytest.approx((11.5, 15.0))]  # 5.0 - 8.5 falls off the map's west edge: dropped
    assert list(oracle.trail) == [pytest.approx((7.5, 15.0))] and oracle.last_xy == pytest.approx((7.5, 15.0))


def _person_3_m_ahead() -> np.ndarray:
    """A target 3 m straight ahead as the camera draws one: rows 24-42 (head at 0.375, feet at 0.667 of the
    height), columns 29-34 (centred)."""
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[24:43, 29:35] = 255
    return mask


def test_feet_are_hidden_by_structure_just_below_the_box_or_by_the_image_s_bottom():
    whole = _person_3_m_ahead()
    assert not feet_hidden(whole, target_box(whole))
    beside = whole.copy()
    beside[43, 0:26] = categories.PALETTE[categories.OBSTACLE]  # below the box's row, but not under its columns
    assert not feet_hidden(beside, target_box(beside))
    behind = whole.copy()
    behind[35:, 20:45] = categories.PALETTE[categories.OBSTACLE]  # a shelf over the legs: rows 24-34 still show
    assert feet_hidden(behind, target_box(behind))
    close = np.zeros((64, 64, 3), np.uint8)
    close[40:, 28:36] = 255
    assert feet_hidden(close, target_box(close))


def test_a_target_behind_a_shelf_is_read_from_its_head_not_from_its_shortened_box():
    whole = _person_3_m_ahead()
    rho, theta = polar_from_box(whole, target_box(whole))  # by its height: 0.5 x 1.75 m x 64 / 19 px = 2.95 m
    assert (rho, theta) == pytest.approx((0.5 * 1.75 * 64 / 19 * 100, 0.0))
    behind = whole.copy()
    behind[35:, 20:45] = categories.PALETTE[categories.OBSTACLE]  # 11 rows left: by height 5.09 m
    rho, theta = polar_from_box(behind, target_box(behind))
    assert rho == pytest.approx(300.0) and theta == pytest.approx(0.0)  # 0.5 x 0.75 m / (0.5 - 24 / 64)


def test_the_chase_waits_while_the_exit_search_turns_after_a_target_gone_out_of_a_side():
    # The low wall of the second test, the target behind it 2.95 m ahead, then walking left to the image's side (its
    # box's left edge at 4 / 64 = 0.0625, inside the 15 % band) and out: the chase, driving round the wall, would
    # go on (0.6 forward, full left); the exit search backs at full speed turning left, and it acts (session 54).
    from uc_evt_bench.geometry import polar_to_bbox
    from uc_evt_bench.hievt.search import SearchReflexes

    def wall_view(x0: int | None) -> np.ndarray:
        mask = np.zeros((64, 64, 3), np.uint8)
        if x0 is not None:
            mask[25:44, x0:x0 + 4] = 255
        mask[50:57, 20:45] = categories.PALETTE[categories.WALL]
        return mask

    reflexes, goal, policy = SearchReflexes(progress_test=True, map_chase=True), polar_to_bbox(300.0, 0.0), np.zeros(2)
    reflexes.reset()
    for x0 in (30, 30, 12, 4):
        reflexes.act(wall_view(x0), policy, goal)
    assert reflexes.exit_search.exited and reflexes.exit_search.side == -1.0
    hidden = reflexes.act(wall_view(None), policy, goal)
    assert reflexes.map_chase.oracle.chasing  # the chase went on planning its way round
    assert hidden.tolist() == [-1.0, -1.0]
