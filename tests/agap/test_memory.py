"""The last-seen plane (``memory_input="last-seen"``, and "last-seen-turned"): hand-worked boxes and values, the same
plane offline and online, shifted with its mask, and a policy that reads it on the control-loop path as in training."""

import numpy as np
import pytest
import torch

from uc_evt_bench.hievt.agap.augment import random_shift
from uc_evt_bench.hievt.agap.config import AGAPConfig, CQLConfig
from uc_evt_bench.hievt.agap.cql import CQLSAC
from uc_evt_bench.hievt.agap.inputs import (TURN_DEG_PER_COMMAND, LastSeen, goal_plane_np, last_seen, network_input,
                                            network_input_np, seen_weight, target_boxes, turned_box,
                                            turned_last_seen)
from uc_evt_bench.hievt.agap.networks import RecurrentTrunk, TanhGaussianActor
from uc_evt_bench.hievt.agap.policy import AGAPPolicy

MEMORY = AGAPConfig(memory_input="last-seen")


@pytest.fixture(scope="module")
def data(tiny_root):
    import minari

    from uc_evt_bench.data.dataset import datasets_root
    from uc_evt_bench.hievt.agap.replay import OfflineData

    with datasets_root(tiny_root):
        return OfflineData.from_minari(minari.load_dataset("test/flexibleroom/tiny-v0"))


def _frames():
    """Five 8 × 8 grey masks: none, a target over rows 2-3 and columns 1-4, none, a pixel at row 0 column 7, none."""
    g = np.zeros((5, 8, 8), np.uint8)
    g[:, 6, :] = 110  # an obstacle row, never the target
    g[1, 2:4, 1:5] = 255
    g[3, 0, 7] = 255
    return g


def test_the_target_box_covers_exactly_its_pixels():
    boxes, seen = target_boxes(_frames())
    assert seen.tolist() == [False, True, False, True, False]
    # columns 1..4 → cx (1 + 5) / 2 / 8, w 4 / 8; rows 2..3 → cy (2 + 4) / 2 / 8, h 2 / 8
    assert boxes[1].tolist() == [0.375, 0.375, 0.5, 0.25]
    assert boxes[3].tolist() == [0.9375, 0.0625, 0.125, 0.125]
    assert boxes[0].tolist() == [0.0, 0.0, 0.0, 0.0]
    for k in (1, 3):
        assert np.array_equal(goal_plane_np(boxes[k], 8), (_frames()[k] == 255).astype(np.float32))


def test_acting_finds_the_batched_boxes_to_the_bit_on_random_frames():
    rng = np.random.default_rng(0)
    frames = np.zeros((200, 84, 84), np.uint8)  # 84: not a power of two, so the quotients round
    for g in frames[1::2]:  # every other frame shows a target
        (y0, y1), (x0, x1) = np.sort(rng.integers(0, 85, (2, 2)), axis=1)
        g[y0:y1 + 1, x0:x1 + 1] = 255
        g[rng.integers(0, 84, 3), rng.integers(0, 84, 3)] = rng.choice([110, 255], 3)
    boxes, value = last_seen(frames)
    tracker = LastSeen()
    for g, b, v in zip(frames, boxes, value):
        box, w = tracker.update(g)
        assert box == tuple(b.tolist()) and w == v


def test_the_last_seen_box_is_held_and_its_value_halves_every_20_steps():
    boxes, value = last_seen(_frames())
    assert boxes[0].tolist() == [0.0, 0.0, 0.0, 0.0] and value[0] == 0.0  # not seen yet
    assert boxes[2].tolist() == boxes[1].tolist() == [0.375, 0.375, 0.5, 0.25]
    assert value[1] == 1.0 and value[3] == 1.0
    assert value[2] == value[4] == np.float32(2 ** (-1 / 20))  # one step since: 0.9659
    many = np.zeros((41, 8, 8), np.uint8)
    many[0, 4, 4] = 255
    _, v = last_seen(many)
    assert v[20] == np.float32(0.5) and v[40] == np.float32(0.25)


def test_acting_tracks_the_same_boxes_and_values_as_the_data():
    tracker, (boxes, value) = LastSeen(), last_seen(_frames())
    for k, g in enumerate(_frames()):
        box, v = tracker.update(g)
        assert list(box) == boxes[k].tolist() and v == value[k]
    tracker.reset()
    assert tracker.update(_frames()[0]) == ((0.0, 0.0, 0.0, 0.0), 0.0)


def test_the_last_seen_box_moves_with_its_mask_and_an_unseen_target_stays_a_blank_plane(data):
    batch = data.sample(np.random.default_rng(0), data.sequence_starts(8), 16, 8)
    batch.seen_weight[0, :3] = 0.0  # the first sequence's first frames: the target not seen yet
    batch.seen_box[0, :3] = 0.0
    shifted = random_shift(batch, 3, torch.Generator().manual_seed(1))
    goal_moved = (shifted.goal_box - batch.goal_box)[:, :, None, :2]
    seen = batch.seen_weight > 0
    assert torch.allclose((shifted.seen_box - batch.seen_box)[seen][:, :2], goal_moved[:, :, 0][seen])
    assert torch.equal(shifted.seen_box[0, :3], torch.zeros(3, 4))
    assert torch.equal(shifted.seen_weight, batch.seen_weight)


def test_a_memory_policy_acts_on_the_control_loop_as_in_training(data):
    torch.manual_seed(0)
    trunk, actor = RecurrentTrunk(MEMORY).eval(), TanhGaussianActor(MEMORY).eval()
    assert trunk.aligner.cnn[0].in_channels == 3
    policy = AGAPPolicy(MEMORY, trunk, actor)
    frames = data.grey[:30].copy()
    frames[10:20][frames[10:20] == 255] = 0  # the target gone for ten steps
    masks = np.repeat(frames[:, :, :, None], 3, axis=-1)
    box = (0.5, 0.55, 0.1, 0.3)
    fast = [policy.act(m, box) for m in masks]
    seen_box, value = last_seen(frames)
    assert value[9] == 1.0 and value[19] == np.float32(2 ** (-10 / 20)) and (seen_box[19] == seen_box[9]).all()
    x, _ = network_input("image", torch.from_numpy(frames)[None], torch.tensor([box] * 30)[None],
                         seen=(torch.from_numpy(seen_box)[None], torch.from_numpy(value)[None]))
    state = None
    for k in range(30):  # step by step, as the existing fast-path test does
        with torch.no_grad():
            _, h, state = trunk(x[:, k:k + 1], state)
            slow, _ = actor(h[0, 0], deterministic=True)
        assert np.array_equal(fast[k], slow.numpy()), k
    one, _ = network_input_np("image", masks[5], box, seen=(tuple(seen_box[5]), value[5]))
    assert np.array_equal(one, x[0, 5].numpy()) and one.shape == (3, 64, 64)
    assert np.array_equal(one[2], goal_plane_np(seen_box[5], 64) * value[5])


def test_a_memory_network_trains_and_refuses_batches_without_the_boxes(data):
    cql = CQLConfig(batch_size=4, seq_len=8, cql_n_actions=3, lr=1e-3, burn_in=2)
    algo = CQLSAC(MEMORY, cql, seed=0)
    batch = data.sample(np.random.default_rng(0), data.sequence_starts(10), 4, 10)
    before = algo.trunk.aligner.cnn[0].weight[:, 2].clone()
    assert np.isfinite(algo.update(batch)["bellman"])
    assert not torch.equal(algo.trunk.aligner.cnn[0].weight[:, 2], before)  # the memory plane's filters learn
    with pytest.raises(ValueError, match="last-seen"):
        algo.update(type(batch)(**{**batch.__dict__, "seen_box": None, "seen_weight": None}))
    with pytest.raises(ValueError, match="memory_input"):
        AGAPConfig(memory_input="lstm")


# --- memory_input="last-seen-turned": the box follows the tracker's own turn commands ---

TURNED = AGAPConfig(memory_input="last-seen-turned")


def test_a_turned_box_moves_across_the_pinhole_view_by_the_turns_bearing():
    # 90° view: normalised x = 0.5 + 0.5 tan(bearing); a box at 0.75 is at atan(0.5) = 26.565° right
    half_right = float(np.degrees(np.arctan(0.5)))
    assert turned_box((0.75, 0.4, 0.1, 0.2), half_right) == (0.5, 0.4, 0.1, 0.2)  # turned right onto it: centre
    assert turned_box((0.5, 0.4, 0.1, 0.2), half_right)[0] == 0.25  # the centre, turned right: a quarter in
    assert turned_box((0.5, 0.4, 0.1, 0.2), -45.0)[0] == 1.0  # a left turn of half the view: the right edge
    assert turned_box((0.5, 0.4, 0.1, 0.2), 60.0)[0] == 0.0  # beyond the left edge: held at it
    assert turned_box((0.3, 0.4, 0.1, 0.2), 0.0)[0] == np.float32(0.3)


def test_a_turn_command_of_one_turns_a_real_tracker_by_the_planes_three_degrees():
    import gymnasium as gym

    import uc_evt_bench  # noqa: F401

    env = gym.make("UCEVT-FlexibleRoom-v0")
    try:
        env.reset(seed=0)
        tracker = env.unwrapped.world.tracker
        before = tracker.yaw
        env.step(np.array([0.0, 1.0], np.float32))
        assert np.degrees(before - tracker.yaw) == pytest.approx(TURN_DEG_PER_COMMAND, abs=1e-9)
    finally:
        env.close()


def test_the_turned_box_stays_put_while_seen_and_follows_the_turns_once_gone():
    frames = _frames()  # the target at frames 1 (cx 0.375) and 3 (a pixel at cx 0.9375)
    turns = np.array([0.0, 1.0, -1.0, 0.5, 1.0], np.float32)
    boxes, value = turned_last_seen(frames, turns)
    plain_boxes, plain_value = last_seen(frames)
    assert np.array_equal(value, plain_value) and np.array_equal(boxes[[0, 1, 3]], plain_boxes[[0, 1, 3]])
    assert boxes[2].tolist() == [turned_box(tuple(plain_boxes[1].tolist()), 3.0)[0], 0.375, 0.5, 0.25]
    assert boxes[4][0] == turned_box(tuple(plain_boxes[3].tolist()), 1.5)[0] and boxes[4][0] < plain_boxes[3][0]
    memory = LastSeen(turned=True)  # acting, frame by frame: the same boxes
    for g, t, b in zip(frames, turns, boxes):
        assert memory.update(g)[0] == tuple(b.tolist())
        memory.turn(t)


def test_a_turned_memory_policy_acts_on_the_control_loop_as_in_training(data):
    torch.manual_seed(0)
    policy = AGAPPolicy(TURNED, RecurrentTrunk(TURNED).eval(), TanhGaussianActor(TURNED).eval())
    frames = data.grey[:30].copy()
    frames[10:20][frames[10:20] == 255] = 0  # the target gone for ten steps
    masks = np.repeat(frames[:, :, :, None], 3, axis=-1)
    box = (0.5, 0.55, 0.1, 0.3)
    fast = np.array([policy.act(m, box) for m in masks])
    # training's plane: the data's boxes turned by the commands taken, here the policy's own
    seen_box, value = turned_last_seen(frames, fast[:, 1])
    assert not np.array_equal(seen_box[19], seen_box[9])  # it turned while the target was gone
    x, _ = network_input("image", torch.from_numpy(frames)[None], torch.tensor([box] * 30)[None],
                         seen=(torch.from_numpy(seen_box)[None], torch.from_numpy(value)[None]))
    state = None
    for k in range(30):
        with torch.no_grad():
            _, h, state = policy.trunk(x[:, k:k + 1], state)
            slow, _ = policy.actor(h[0, 0], deterministic=True)
        assert np.array_equal(fast[k], slow.numpy()), k


def test_turned_data_hold_the_turned_boxes(tiny_root, data):
    import minari

    from uc_evt_bench.data.dataset import datasets_root
    from uc_evt_bench.hievt.agap.replay import OfflineData

    with datasets_root(tiny_root):
        turned = OfflineData.from_minari(minari.load_dataset("test/flexibleroom/tiny-v0"),
                                         memory_input="last-seen-turned")
    s, t = turned.episode_start[0], turned.episode_steps[0]
    boxes, value = turned_last_seen(data.grey[s:s + t + 1], data.action[s:s + t + 1, 1])
    assert np.array_equal(turned.seen_box[s:s + t + 1], boxes) and np.array_equal(turned.seen_weight, data.seen_weight)
    with pytest.raises(ValueError, match="memory_input must be one of"):
        OfflineData.from_minari(None, memory_input="turned")


def test_the_last_seen_plane_is_correctly_rounded():
    # ages 12 and 13 at SEEN_HALF_LIFE 20: 2 ** -0.6 = 0.65975394448..., the nearest float32 0x3f28e5a2, where
    # numpy's AVX-512 exp2 gives 0x3f28e5a3 (tests/agap/test_portable_math.py); 2 ** -0.65 = 0.63728032419...,
    # 0x3f2324ce
    assert [int(seen_weight(age).view(np.uint32)) for age in (12, 13)] == [0x3F28E5A2, 0x3F2324CE]
    assert seen_weight(0) == 1.0 and seen_weight(20) == 0.5 and seen_weight(np.inf) == 0.0
    assert seen_weight(np.array([[40, 60]])).tolist() == [[0.25, 0.125]]
