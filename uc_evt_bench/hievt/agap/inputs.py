"""Observation → network input: the mask as one grey plane and the goal box drawn as a second plane.

The paper feeds the VFM mask and the spatial goal "at image level" to the aligner. The mask's colours are
fixed per category (target white), so one luminance plane keeps them apart at a third of the memory: the
target is 255, other people, obstacles, walls and vehicles 96–124, background 0.
"""

from __future__ import annotations

import functools

import numpy as np
import torch

GREY_WEIGHTS = (77, 150, 29)  # BT.601 luma in 1/256ths: white stays exactly 255
TARGET_GREY = 255  # the target's grey level; with mask_input "target" the plane is 1 there and 0 elsewhere


def grey(mask: np.ndarray) -> np.ndarray:
    """(..., S, S, 3) uint8 mask → (..., S, S) uint8 luminance."""
    m = mask.astype(np.uint16)
    w = GREY_WEIGHTS
    return ((m[..., 0] * w[0] + m[..., 1] * w[1] + m[..., 2] * w[2]) >> 8).astype(np.uint8)


def goal_plane(boxes: torch.Tensor, size: int) -> torch.Tensor:
    """(..., 4) normalised boxes (cx, cy, w, h) → (..., size, size) planes: 1 on pixels whose centre is inside."""
    centres = (torch.arange(size, dtype=boxes.dtype, device=boxes.device) + 0.5) / size
    cx, cy, w, h = boxes.unbind(-1)
    inside_x = (centres - cx[..., None]).abs() <= w[..., None] / 2
    inside_y = (centres - cy[..., None]).abs() <= h[..., None] / 2
    return (inside_y[..., :, None] & inside_x[..., None, :]).to(boxes.dtype)


def goal_plane_np(box, size: int) -> np.ndarray:
    """:func:`goal_plane` of one box in NumPy float32: the same IEEE operations, so the same pixels."""
    centres = (np.arange(size, dtype=np.float32) + np.float32(0.5)) / np.float32(size)
    cx, cy, w, h = (np.float32(v) for v in box)
    inside_x = np.abs(centres - cx) <= w / np.float32(2)
    inside_y = np.abs(centres - cy) <= h / np.float32(2)
    return (inside_y[:, None] & inside_x[None, :]).astype(np.float32)


def mask_plane(grey_masks: torch.Tensor, mask_input: str = "categories") -> torch.Tensor:
    """(..., S, S) uint8 grey masks → (..., S, S) float plane in [0, 1], as ``AGAPConfig.mask_input`` says."""
    if mask_input == "target":
        return (grey_masks == TARGET_GREY).float()
    return grey_masks.float() / 255.0


def planes(grey_masks: torch.Tensor, boxes: torch.Tensor, mask_input: str = "categories") -> torch.Tensor:
    """(..., S, S) uint8 grey masks and (..., 4) goal boxes → (..., 2, S, S) float input in [0, 1]."""
    size = grey_masks.shape[-1]
    return torch.stack([mask_plane(grey_masks, mask_input), goal_plane(boxes.float(), size)], dim=-3)


def network_input(goal_input: str, grey_masks: torch.Tensor, boxes: torch.Tensor, mask_input: str = "categories"):
    """The trunk's (planes, goal vector or None) for ``AGAPConfig.goal_input``: "image" draws the goal as a plane,
    "vector" passes the box's numbers beside a mask-only plane, "none" drops the goal."""
    if goal_input == "image":
        return planes(grey_masks, boxes, mask_input), None
    return mask_plane(grey_masks, mask_input).unsqueeze(-3), (boxes.float() if goal_input == "vector" else None)


@functools.lru_cache(maxsize=16)
def _cached_goal_plane(box: tuple[float, ...], size: int) -> np.ndarray:
    plane = goal_plane_np(box, size)
    plane.flags.writeable = False
    return plane


def network_input_np(goal_input: str, mask: np.ndarray, box, mask_input: str = "categories"):
    """:func:`network_input` of one env mask in NumPy (the control-loop path): (P, S, S) float32 planes and a
    (4,) float32 goal vector or None; the same pixels and numbers as the torch version."""
    size, image_goal = mask.shape[0], goal_input == "image"
    x = np.empty((2 if image_goal else 1, size, size), np.float32)
    if mask_input == "target":
        x[0] = grey(mask) == TARGET_GREY
    else:
        np.divide(grey(mask), np.float32(255.0), out=x[0], dtype=np.float32)
    if not image_goal:
        return x, (np.asarray(box, dtype=np.float32) if goal_input == "vector" else None)
    # The goal stays put for many steps: drawing its plane once per goal saves ~8 % of a control step.
    x[1] = _cached_goal_plane(tuple(float(v) for v in box), size)
    return x, None
