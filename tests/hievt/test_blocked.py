"""Reading a blocked forward move from the mask: the turn's homography, and a real FlexibleRoom drive into a wall."""

import math

import numpy as np

from uc_evt_bench.hievt.blocked import OUTSIDE, BlockedMoveTest, turned_view, unexplained_change
from uc_evt_bench.world.categories import OBSTACLE, PALETTE

STRUCTURE_CODE = PALETTE[OBSTACLE, 1]
AHEAD = np.array([1.0, 0.0], np.float32)
TURN_RIGHT = np.array([0.0, 1.0], np.float32)  # 3 degrees a step


def _stripe(col: int) -> np.ndarray:
    codes = np.zeros((64, 64), np.uint8)
    codes[:, col] = STRUCTURE_CODE
    return codes


def test_a_right_turn_moves_a_column_left_by_the_pinhole_angle():
    # f = 32 px, centre 31.5. Column 40 is 8.5 px right: atan(8.5/32) = 14.88 deg; after a 3 deg right turn
    # 11.88 deg, 32 tan(11.88 deg) = 6.73 px, so column 31.5 + 6.73 = 38.2, the pixel 38.
    turned = turned_view(_stripe(40), 3.0)
    assert np.flatnonzero(turned[32] == STRUCTURE_CODE).tolist() == [38]
    assert (turned[1:63, 38] == STRUCTURE_CODE).all()  # a rotation about the vertical axis keeps columns straight


def test_a_left_turn_moves_it_right_and_uncovers_the_left_edge():
    turned = turned_view(_stripe(40), -3.0)
    # 8.5 px -> 14.88 + 3 = 17.88 deg -> 32 tan = 10.32 px -> column 41.8, the pixel 42
    assert np.flatnonzero(turned[32] == STRUCTURE_CODE).tolist() == [42]
    # the leftmost column was outside the old view: tan(45 - 3 deg) * 32 = 28.8 px < 31.5 px from the centre
    assert turned[32, 0] == OUTSIDE and turned[32, 63] == 0


def test_no_turn_is_the_same_view():
    codes = _stripe(10)
    assert (turned_view(codes, 0.0) == codes).all()


def _held_target_room(make_env):
    env = make_env(distractors=0)
    obs, _ = env.reset(seed=0)
    world = env.unwrapped.world
    world.target.walker.path, world.target.walker.pause_left_s = [], 1e9  # the target stands still
    return env, obs, world.tracker


def test_driving_into_a_wall_changes_the_view_until_the_wall_stops_the_tracker(make_env):
    env, obs, tracker = _held_target_room(make_env)
    tracker.yaw = 0.0  # square on to the room's walls, so the last one stops it dead rather than letting it slide
    moving, blocked = [], []
    for _ in range(150):  # 15 s at 1 m/s: the room is 12 m across
        before, previous = (tracker.x, tracker.y), obs["mask"]
        obs, *_ = env.step(AHEAD)
        change, structure = unexplained_change(previous, obs["mask"], 0.0)
        moved = math.dist(before, (tracker.x, tracker.y))
        if moved > 0.09:
            moving.append(change)
        elif moved == 0.0:  # not a slide along the wall, which moves the tracker a little
            blocked.append((change, structure))
    assert len(moving) > 10 and len(blocked) > 10
    assert all(change > 0.01 for change in moving[:10])  # the first metre, furniture and walls in view
    assert all(change == 0.0 and structure > 0.05 for change, structure in blocked)


def test_a_turn_on_the_spot_is_mostly_explained_by_the_rotation(make_env):
    env, obs, _tracker = _held_target_room(make_env)
    explained, ignored = 0.0, 0.0
    for _ in range(5):
        previous = obs["mask"]
        obs, *_ = env.step(TURN_RIGHT)
        explained += unexplained_change(previous, obs["mask"], 3.0)[0]
        ignored += unexplained_change(previous, obs["mask"], 0.0)[0]
    # what remains is the nearest-pixel sampling at the edges of the structure (0.20 against 0.63 measured)
    assert explained < 0.4 * ignored


def test_a_remembered_answer_is_given_only_to_the_same_question():
    wall = np.zeros((64, 64, 3), np.uint8)
    wall[:, 20:44] = PALETTE[OBSTACLE]
    nearer = np.zeros_like(wall)
    nearer[:, 16:48] = PALETTE[OBSTACLE]
    looks_blocked = BlockedMoveTest()  # looks_blocked with a memory of its last question
    assert looks_blocked(wall, wall.copy(), 0.0)
    assert not looks_blocked(wall, nearer, 0.0)  # a new mask: asked afresh
    assert looks_blocked(wall, wall, 0.0)
    assert not looks_blocked(wall, wall, 3.0)  # the same masks, another turn: a 3° turn would have moved the wall
