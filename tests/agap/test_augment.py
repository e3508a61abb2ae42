"""The training-time augmentations (``augment``): the random shift of a sequence batch's mask and goal planes, the
random occlusion of its target and the random left-right mirror, with hand-worked pixels, boxes and plane
values."""

import dataclasses

import numpy as np
import pytest
import torch

from uc_evt_bench.hievt.agap.augment import (OBSTACLE_GREY, mirror_sequences, occlude_sequences, random_mirror,
                                             random_occlusion, random_shift, shift_sequences)
from uc_evt_bench.hievt.agap.config import CQLConfig
from uc_evt_bench.hievt.agap.inputs import goal_plane, last_seen
from uc_evt_bench.hievt.agap.replay import SequenceBatch


def test_a_pixel_and_its_goal_box_move_by_the_same_pixels():
    grey = torch.zeros(1, 2, 4, 4, dtype=torch.uint8)
    grey[0, :, 1, 2] = 255
    box = torch.tensor([[[0.5, 0.5, 0.25, 0.25]] * 2])  # covers rows 1-2, columns 1-2
    moved, moved_box = shift_sequences(grey, box, torch.tensor([1]), torch.tensor([-1]))  # 1 right, 1 up
    expected = torch.zeros(4, 4, dtype=torch.uint8)
    expected[0, 3] = 255
    assert torch.equal(moved[0, 0], expected) and torch.equal(moved[0, 1], expected)
    assert torch.allclose(moved_box, torch.tensor([[[0.75, 0.25, 0.25, 0.25]] * 2]))
    # the goal plane drawn from the moved box is the old plane moved the same way
    old, new = goal_plane(box[0, 0], 4), goal_plane(moved_box[0, 0], 4)
    assert torch.equal(new[0, 1:], old[1, :3])


def test_pixels_shifted_in_repeat_the_edge_and_each_sequence_has_its_own_shift():
    row = torch.tensor([10, 20, 30, 40], dtype=torch.uint8)
    grey = row.expand(2, 1, 4, 4).clone()  # every row 10 20 30 40
    moved, _ = shift_sequences(grey, torch.zeros(2, 1, 4), torch.tensor([2, -1]), torch.tensor([0, 0]))
    assert moved[0, 0, 0].tolist() == [10, 10, 10, 20]
    assert moved[1, 0, 0].tolist() == [20, 30, 40, 40]


def _batch(n=8):
    rng = np.random.default_rng(0)
    grey = torch.from_numpy((rng.random((n, 3, 16, 16)) * 255).astype(np.uint8))
    z = torch.zeros
    return SequenceBatch(grey, torch.full((n, 3, 4), 0.5), z(n, 3), z(n, 2, 2), z(n, 2), z(n, 2, dtype=torch.bool),
                         torch.ones(n, 2, dtype=torch.bool))


def test_no_shift_is_the_batch_itself_and_a_shift_stays_within_its_bound():
    batch = _batch()
    assert random_shift(batch, 0) is batch
    shifted = random_shift(batch, 2, torch.Generator().manual_seed(0))
    offsets = (shifted.goal_box - batch.goal_box) * 16  # pixels
    assert offsets[..., :2].abs().max() <= 2 and torch.equal(offsets[..., 2:], torch.zeros(8, 3, 2))
    assert torch.equal(offsets[:, 0], offsets[:, 2])  # one shift for all of a sequence's frames
    assert len({tuple(o.tolist()) for o in offsets[:, 0, :2]}) > 1  # and not the same for every sequence
    for field in ("iou", "action", "reward", "terminated", "teacher"):
        assert getattr(shifted, field) is getattr(batch, field)


def test_the_shift_bound_must_be_a_small_whole_number_of_pixels():
    for bad in (-1, 16, 2.5):
        with pytest.raises(ValueError, match="shift_px"):
            CQLConfig(shift_px=bad)


def _seen_batch(masks: np.ndarray) -> SequenceBatch:
    """One sequence per (L + 1, S, S) mask array in ``masks``, its last-seen plane from those masks."""
    planes = [last_seen(m) for m in masks]
    n, length = masks.shape[:2]
    z = torch.zeros
    return SequenceBatch(torch.from_numpy(masks), z(n, length, 4), z(n, length), z(n, length - 1, 2),
                         z(n, length - 1), z(n, length - 1, dtype=torch.bool),
                         torch.ones(n, length - 1, dtype=torch.bool),
                         torch.from_numpy(np.stack([b for b, _ in planes])),
                         torch.from_numpy(np.stack([w for _, w in planes])))


def test_a_hidden_frame_shows_an_obstacle_box_over_the_target_and_the_plane_keeps_the_box_before():
    masks = np.zeros((1, 5, 8, 8), np.uint8)
    masks[0, :4, 2:4, 4] = 255  # the target: rows 2-3, column 4, on frames 0-3; gone on frame 4
    masks[0, 1, 2:4, 5] = 255  # two columns wide on frame 1
    masks[0, 2, 0, 0] = 110  # a wall pixel away from the target
    batch = _seen_batch(masks)
    out = occlude_sequences(batch, torch.tensor([[False, False, True, False, False]]))
    expected = np.zeros((8, 8), np.uint8)
    expected[1:5, 3:6] = OBSTACLE_GREY  # rows 2-3, column 4, one pixel wider on every side
    expected[0, 0] = 110
    assert OBSTACLE_GREY == 124  # (60 * 77 + 170 * 150 + 60 * 29) >> 8
    assert np.array_equal(out.grey[0, 2].numpy(), expected)
    assert torch.equal(out.grey[0, [0, 1, 3, 4]], batch.grey[0, [0, 1, 3, 4]]) and batch.grey[0, 2, 2, 4] == 255
    # frame 2: frame 1's box (columns 4-5 of 8, rows 2-3), a step old; frame 3 shows the target again; frame 4
    # is a step after frame 3, as before
    assert out.seen_box[0, 2].tolist() == [0.625, 0.375, 0.25, 0.25]
    assert out.seen_weight[0].tolist() == pytest.approx([1.0, 1.0, 2 ** -0.05, 1.0, 2 ** -0.05])
    assert torch.equal(out.seen_box[0, [0, 1, 3, 4]], batch.seen_box[0, [0, 1, 3, 4]])
    for field in ("goal_box", "iou", "action", "reward", "terminated", "teacher"):
        assert getattr(out, field) is getattr(batch, field)


def test_the_carried_plane_is_the_one_acting_reads_from_the_occluded_masks():
    # The target walks across, hides by itself on frames 6-8 and leaves on frame 12; sequences are hidden from
    # frames 2, 5 and 10 on: the plane must be last_seen's of what the occluded masks show.
    masks = np.zeros((3, 14, 16, 16), np.uint8)
    for t in [*range(6), 9, 10, 11]:
        masks[:, t, 5:9, t:t + 2] = 255
    hidden = torch.zeros(3, 14, dtype=torch.bool)
    hidden[0, 2:5], hidden[1, 5:10], hidden[2, 10:14] = True, True, True
    out = occlude_sequences(_seen_batch(masks), hidden)
    assert not (out.grey[hidden] == 255).any()
    for b in range(3):
        box, value = last_seen(out.grey[b].numpy())
        assert np.array_equal(out.seen_box[b].numpy(), box)
        assert np.allclose(out.seen_weight[b].numpy(), value, rtol=1e-6, atol=0)
    assert out.seen_weight[1, 9].item() == pytest.approx(2 ** (-5 / 20))  # frame 4's box, five steps on


def test_an_occlusion_is_one_run_after_a_sequences_first_observation():
    batch = _seen_batch(np.zeros((1, 3, 8, 8), np.uint8))
    with pytest.raises(ValueError, match="after a sequence's first observation"):
        occlude_sequences(batch, torch.tensor([[True, False, False]]))
    batch = _seen_batch(np.zeros((1, 5, 8, 8), np.uint8))
    with pytest.raises(ValueError, match="one run of observations"):
        occlude_sequences(batch, torch.tensor([[False, True, False, True, False]]))


def test_random_occlusion_hides_one_run_per_chosen_sequence_within_its_bound():
    masks = np.zeros((200, 9, 8, 8), np.uint8)
    masks[:, :, 3:5, 3:5] = 255  # the target on every frame
    batch = _seen_batch(masks)
    rng = np.random.default_rng(0)
    assert random_occlusion(batch, 0.0, 4, rng) is batch
    out = random_occlusion(batch, 0.5, 4, rng)
    hidden = ~(out.grey == 255).flatten(2).any(-1)  # (200, 9): the frames without target pixels
    runs = hidden.sum(1)
    assert not hidden[:, 0].any() and runs.max() <= 4
    assert 70 <= int((runs > 0).sum()) <= 130  # about half of the 200 sequences
    assert {int(r) for r in runs} == {0, 1, 2, 3, 4}
    for row in hidden[runs > 0]:  # one run each: its frames are consecutive
        frames = row.nonzero()[:, 0]
        assert int(frames[-1] - frames[0]) + 1 == len(frames)


def test_the_occlusion_settings_are_checked():
    for bad in (-0.1, 1.5):
        with pytest.raises(ValueError, match="occlude_prob"):
            CQLConfig(occlude_prob=bad)
    for bad in (0, 2.5):
        with pytest.raises(ValueError, match="occlude_steps"):
            CQLConfig(occlude_steps=bad)


def test_a_mirrored_sequence_has_its_pixels_boxes_and_turns_on_the_other_side():
    masks = np.zeros((2, 3, 8, 8), np.uint8)
    masks[:, :2, 2:4, 1] = 255  # the target: rows 2-3, column 1 (of 0-7), on frames 0-1; gone on frame 2
    masks[:, 0, 7, 6] = 110  # a wall pixel
    batch = _seen_batch(masks)
    goal = torch.tensor([0.25, 0.5, 0.25, 0.5])  # columns 1-2, rows 2-5
    action = torch.tensor([[0.5, 0.3], [-0.2, -1.0]])
    batch = dataclasses.replace(batch, goal_box=goal.expand(2, 3, 4).clone(), action=action.expand(2, 2, 2).clone())
    out = mirror_sequences(batch, torch.tensor([True, False]))
    expected = np.zeros((8, 8), np.uint8)
    expected[2:4, 6] = 255  # column 1 is column 6 in the mirror
    expected[7, 1] = 110
    assert np.array_equal(out.grey[0, 0].numpy(), expected)
    assert out.goal_box[0, 0].tolist() == [0.75, 0.5, 0.25, 0.5]  # columns 5-6
    assert torch.equal(goal_plane(out.goal_box[0, 0], 8), goal_plane(goal, 8).flip(-1))
    assert torch.equal(out.action[0], torch.tensor([[0.5, -0.3], [-0.2, 1.0]]))  # forward kept, turn negated
    # frames 0-1 saw the target at column 1 (cx 0.1875), mirrored 0.8125; frame 2 carries that box on
    assert out.seen_box[0, :, 0].tolist() == [0.8125] * 3 and out.seen_box[0, 0, 2:].tolist() == [0.125, 0.25]
    box, value = last_seen(out.grey[0].numpy())  # what acting would read from the mirrored masks
    assert np.array_equal(out.seen_box[0].numpy(), box) and np.array_equal(out.seen_weight[0].numpy(), value)
    for field in ("grey", "goal_box", "action", "seen_box"):  # the other sequence stays
        assert torch.equal(getattr(out, field)[1], getattr(batch, field)[1])
    for field in ("iou", "reward", "terminated", "teacher", "seen_weight"):
        assert getattr(out, field) is getattr(batch, field)


def test_a_mirror_keeps_a_box_never_seen_at_zero():
    batch = _seen_batch(np.zeros((1, 3, 8, 8), np.uint8))  # no target yet: the zero box, value 0
    out = mirror_sequences(batch, torch.tensor([True]))
    assert out.seen_box.abs().sum() == 0 and out.seen_weight.abs().sum() == 0


def test_random_mirror_flips_about_the_share_asked_and_draws_nothing_at_zero():
    masks = np.zeros((400, 2, 8, 8), np.uint8)
    masks[:, :, 3, 0] = 255  # the target in the left column
    batch = _seen_batch(masks)
    rng = np.random.default_rng(0)
    assert random_mirror(batch, 0.0, rng) is batch
    assert rng.random() == np.random.default_rng(0).random()  # the stream untouched by prob 0
    flipped = (random_mirror(batch, 0.5, rng).grey[:, 0, 3, 7] == 255).sum()
    assert 160 <= int(flipped) <= 240  # about half of 400
    assert bool((random_mirror(batch, 1.0, rng).grey[:, :, 3, 7] == 255).all())


def test_the_mirror_share_is_checked():
    for bad in (-0.1, 1.5):
        with pytest.raises(ValueError, match="mirror_prob"):
            CQLConfig(mirror_prob=bad)
