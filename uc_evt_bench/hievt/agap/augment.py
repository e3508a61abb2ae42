"""Training-time image augmentation of a sequence batch: a random shift of the mask and goal planes together
(and of the last-seen box, which is read from the masks).

Not in the paper. DrQ (Kostrikov et al. 2021) regularises pixel-based RL by shifting each image a few pixels
with edge padding. Here the mask and the goal box move by the same pixels, so what the policy must act on,
the target's place and size relative to the goal box, is unchanged, as are the IoU rewards; what changes is
where in the view the pair sits, which a policy trained in one room might otherwise tie itself to. One shift
per sequence keeps a sequence's frames consistent with each other (a camera mounted a little differently).
"""

from __future__ import annotations

import dataclasses

import torch

from uc_evt_bench.hievt.agap.replay import SequenceBatch


def shift_sequences(grey: torch.Tensor, goal_box: torch.Tensor, dx: torch.Tensor, dy: torch.Tensor):
    """(B, T, S, S) masks and (B, T, 4) normalised goal boxes, each sequence b moved dx[b] pixels right and dy[b]
    pixels down; pixels shifted in repeat the edge. Returns the new (masks, goal boxes)."""
    size = grey.shape[-1]
    pixels = torch.arange(size)
    rows = (pixels[None, :] - dy[:, None]).clamp(0, size - 1)  # (B, S): source row of each output row
    cols = (pixels[None, :] - dx[:, None]).clamp(0, size - 1)
    b = torch.arange(grey.shape[0])[:, None, None, None]
    t = torch.arange(grey.shape[1])[None, :, None, None]
    moved = grey[b, t, rows[:, None, :, None], cols[:, None, None, :]]
    return moved, shift_boxes(goal_box, dx, dy, size)


def shift_boxes(boxes: torch.Tensor, dx: torch.Tensor, dy: torch.Tensor, size: int) -> torch.Tensor:
    """(B, T, 4) normalised boxes of ``size``-pixel images, each sequence b moved dx[b], dy[b] pixels."""
    offset = torch.stack([dx, dy, torch.zeros_like(dx), torch.zeros_like(dx)], dim=-1).to(boxes.dtype) / size
    return boxes + offset[:, None, :]


def random_shift(batch: SequenceBatch, max_px: int, generator: torch.Generator | None = None) -> SequenceBatch:
    """``batch`` with each sequence shifted by dx, dy drawn uniformly from [-max_px, max_px] (0: unchanged)."""
    if max_px == 0:
        return batch
    n = batch.grey.shape[0]
    dx, dy = torch.randint(-max_px, max_px + 1, (2, n), generator=generator)
    grey, goal_box = shift_sequences(batch.grey, batch.goal_box, dx, dy)
    moved = {}
    if batch.seen_box is not None:  # the last-seen box moves with the mask it was read from (its zero box stays)
        seen = batch.seen_weight > 0
        moved["seen_box"] = torch.where(seen[..., None], shift_boxes(batch.seen_box, dx, dy, grey.shape[-1]),
                                        batch.seen_box)
    return dataclasses.replace(batch, grey=grey, goal_box=goal_box, **moved)
