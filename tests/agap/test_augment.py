"""The random shift of a sequence batch's mask and goal planes (``augment``): hand-worked pixels and boxes."""

import numpy as np
import pytest
import torch

from uc_evt_bench.hievt.agap.augment import random_shift, shift_sequences
from uc_evt_bench.hievt.agap.config import CQLConfig
from uc_evt_bench.hievt.agap.inputs import goal_plane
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
