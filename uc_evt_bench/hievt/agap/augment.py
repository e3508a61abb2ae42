"""Training-time augmentation of a sequence batch: a random shift of the mask and goal planes together (and of
the last-seen box, which is read from the masks), a random occlusion of the target, and a random left-right
mirror of whole sequences.

Not in the paper. DrQ (Kostrikov et al. 2021) regularises pixel-based RL by shifting each image a few pixels
with edge padding. Here the mask and the goal box move by the same pixels, so what the policy must act on,
the target's place and size relative to the goal box, is unchanged, as are the IoU rewards; what changes is
where in the view the pair sits, which a policy trained in one room might otherwise tie itself to. One shift
per sequence keeps a sequence's frames consistent with each other (a camera mounted a little differently).

The occlusion is not in the paper either. In the training room the target is seldom hidden (11 % of a mask's
pixels are obstacles there, 46-52 % in ContainerYard and Supermarket), so the data hold few steps where the
teacher, which sees through obstacles, goes on after a target the mask no longer shows; in the unseen scenes
most lost episodes lose a target hidden in view. Hiding the target for a while behind a box of obstacle grey
makes such steps: the teacher's actions and the rewards stay those of the real target, the mask and the
last-seen plane become what acting would have read.

The mirror is not in the paper either. The task is symmetric left to right: a world seen in a mirror is a world
too, the target on the other side of the view, the goal's bearing of the other sign, and the teacher's turn of
the other sign (the env's turn command, positive right). The IoU and the rho/theta rewards are the same in the
mirror (|theta - theta*| keeps its size), so a mirrored sequence, the masks, goal boxes and last-seen boxes
flipped about the image's vertical centre line and every turn command negated, is a sequence the teacher could
have made. Mirroring whole sequences keeps the LSTM's history consistent.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch

from uc_evt_bench.hievt.agap.inputs import SEEN_HALF_LIFE, TARGET_GREY, grey
from uc_evt_bench.hievt.agap.replay import SequenceBatch
from uc_evt_bench.world.categories import OBSTACLE, PALETTE

OBSTACLE_GREY = int(grey(PALETTE[OBSTACLE][None, None])[0, 0])  # what an obstacle's mask colour turns into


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


def occlude_sequences(batch: SequenceBatch, hidden: torch.Tensor) -> SequenceBatch:
    """``batch`` with the target hidden on the observations where ``hidden`` (B, L + 1) is True, in each sequence
    one run of observations after its first: on each such frame the target's bounding rectangle, one pixel wider
    on every side, is painted obstacle grey. The last-seen plane from the run's start on, until the target is
    seen again, keeps the box of the observation before the run, its value halving every ``SEEN_HALF_LIFE``
    steps from there, as ``LastSeen`` would have made it."""
    if bool(hidden[:, 0].any()):
        raise ValueError("an occlusion starts after a sequence's first observation (the plane carries on from it)")
    if bool(((hidden[:, 1:] & ~hidden[:, :-1]).sum(1) > 1).any()):
        raise ValueError("a sequence is occluded over one run of observations, not several")
    b, t = hidden.nonzero(as_tuple=True)  # only the hidden frames: a few in ten of a batch's
    frames = batch.grey[b, t]  # (K, S, S)
    target = frames == TARGET_GREY
    rows, cols = _widened_span(target.any(-1)), _widened_span(target.any(-2))  # (K, S) each
    painted = frames.masked_fill(rows[:, :, None] & cols[:, None, :], OBSTACLE_GREY)
    moved = {"grey": batch.grey.index_put((b, t), painted)}  # a new tensor: the sampled batch stays as it was
    if batch.seen_box is not None:
        moved.update(_carried_memory(batch.seen_box, batch.seen_weight, hidden))
    return dataclasses.replace(batch, **moved)


def _widened_span(hit: torch.Tensor) -> torch.Tensor:
    """(..., S) bool, the rows (or columns) that hold target pixels → (..., S) bool: from one before the first to
    one after the last of them (none where there are none)."""
    inside = (hit.cumsum(-1) > 0) & (hit.flip(-1).cumsum(-1).flip(-1) > 0)
    widened = inside.clone()
    widened[..., 1:] |= inside[..., :-1]
    widened[..., :-1] |= inside[..., 1:]
    return widened


def _carried_memory(seen_box: torch.Tensor, seen_weight: torch.Tensor, hidden: torch.Tensor) -> dict:
    """The last-seen boxes and values with the target unseen on ``hidden`` frames: from the first hidden frame of
    a sequence until a frame that shows the target again (value 1, not hidden), the box before that frame, aged."""
    n = seen_box.shape[1]
    seen_now = (seen_weight == 1) & ~hidden
    start = torch.where(hidden.any(1), hidden.float().argmax(1), torch.full_like(hidden[:, 0], n, dtype=torch.long))
    steps = torch.arange(n)[None, :]
    after = steps >= start[:, None]
    # carried: after the start, up to (not including) the first frame after it that shows the target
    carried = after & (torch.cumsum((seen_now & after).long(), 1) == 0)
    before = (start - 1).clamp(min=0)
    rows = torch.arange(len(start))
    box0, value0 = seen_box[rows, before], seen_weight[rows, before]  # (B, 4), (B,)
    age = (steps - before[:, None]).float()
    aged = value0[:, None] * torch.exp2(-age / SEEN_HALF_LIFE)
    return {"seen_box": torch.where(carried[..., None], box0[:, None, :], seen_box),
            "seen_weight": torch.where(carried, aged, seen_weight).to(seen_weight.dtype)}


def random_occlusion(batch: SequenceBatch, prob: float, max_steps: int,
                     rng: np.random.Generator) -> SequenceBatch:
    """``batch`` with each sequence, with probability ``prob``, occluded (:func:`occlude_sequences`) over a run of
    1 to ``max_steps`` observations starting at a uniformly drawn observation after the first (0: unchanged)."""
    if prob == 0.0:
        return batch
    n, length = batch.grey.shape[:2]
    chosen = rng.random(n) < prob
    start = rng.integers(1, length, size=n)
    steps = rng.integers(1, max_steps + 1, size=n)
    t = np.arange(length)[None, :]
    hidden = chosen[:, None] & (t >= start[:, None]) & (t < (start + steps)[:, None])
    return occlude_sequences(batch, torch.from_numpy(hidden))


TURN = 1  # the action's angular-velocity component (positive turns right), negated in the mirror


def mirror_sequences(batch: SequenceBatch, mirrored: torch.Tensor) -> SequenceBatch:
    """``batch`` with the sequences where ``mirrored`` (B,) is True seen in a left-right mirror: each mask's
    columns reversed, each box's centre x at 1 - cx (a box covers the mirrored pixels: :func:`goal_plane` marks a
    pixel by its centre's distance from cx, and the centres of columns j and S - 1 - j lie at x and 1 - x), the
    last-seen box mirrored where there is one (its zero box stays), and the turn command negated. The rewards,
    the IoU targets, the ends and the teacher flags stay: a mirror changes none of them."""
    pick = mirrored.to(torch.bool)
    frames = pick[:, None, None, None]
    moved = {"grey": torch.where(frames, batch.grey.flip(-1), batch.grey),
             "goal_box": torch.where(pick[:, None, None], _mirrored_boxes(batch.goal_box), batch.goal_box)}
    sign = torch.ones(batch.action.shape[-1], dtype=batch.action.dtype)
    sign[TURN] = -1.0
    moved["action"] = torch.where(pick[:, None, None], batch.action * sign, batch.action)
    if batch.seen_box is not None:
        flip = pick[:, None] & (batch.seen_weight > 0)
        moved["seen_box"] = torch.where(flip[..., None], _mirrored_boxes(batch.seen_box), batch.seen_box)
    return dataclasses.replace(batch, **moved)


def _mirrored_boxes(boxes: torch.Tensor) -> torch.Tensor:
    """(..., 4) normalised (cx, cy, w, h) → the same boxes with cx at 1 - cx."""
    return torch.cat([1.0 - boxes[..., :1], boxes[..., 1:]], dim=-1)


def random_mirror(batch: SequenceBatch, prob: float, rng: np.random.Generator) -> SequenceBatch:
    """``batch`` with each sequence, with probability ``prob``, mirrored left to right (:func:`mirror_sequences`);
    0: the batch itself, and nothing drawn from ``rng`` (a run without the mirror draws as it did before it)."""
    if prob == 0.0:
        return batch
    return mirror_sequences(batch, torch.from_numpy(rng.random(batch.grey.shape[0]) < prob))
