"""Observation → network input: the mask as one grey plane and the goal box drawn as a second plane (and, with
``memory_input="last-seen"``, the target's last-seen box as a third).

The paper feeds the VFM mask and the spatial goal "at image level" to the aligner. The mask's colours are
fixed per category (target white), so one luminance plane keeps them apart at a third of the memory: the
target is 255, other people, obstacles, walls and vehicles 96–124, background 0.
"""

from __future__ import annotations

import functools
import math

import cv2
import numpy as np
import torch

from uc_evt_bench.geometry import CAMERA_HFOV_DEG
from uc_evt_bench.world.camera import box_of

GREY_WEIGHTS = (77, 150, 29)  # BT.601 luma in 1/256ths: white stays exactly 255
TARGET_GREY = 255  # the target's grey level; with mask_input "target" the plane is 1 there and 0 elsewhere
SEEN_HALF_LIFE = 20  # steps (2 s at the env's 10 Hz) over which the last-seen plane's value halves
NO_BOX = (0.0, 0.0, 0.0, 0.0)  # the last-seen box before the target was first seen: a plane of zeros
TURN_DEG_PER_COMMAND = 3.0  # the env's turn command 1 is 30 deg/s (ANGULAR_SCALE_DPS) over a 0.1 s step
_HALF_VIEW_TAN = math.tan(math.radians(CAMERA_HFOV_DEG / 2))
# cv2's weighted sum of one frame's colours in 256ths, less a half and a 512th: cv2 rounds to the nearest byte, and
# the sum, x / 256 for an integer x below 2^16, is exact in float32 and never a 512th from a half, so the rounding
# gives x >> 8 for every colour (tests/agap/test_inference_path.py)
_GREY_ROW = np.array([[*(w / 256 for w in GREY_WEIGHTS), -0.5 + 1 / 512]], np.float32)
# the mask plane's value at each grey level: numpy's float32 quotient by 255, as the training data's mask_plane has it
_PLANE_OF_GREY = {"categories": np.arange(256, dtype=np.uint8) / np.float32(255.0),
                  "target": (np.arange(256) == TARGET_GREY).astype(np.float32)}


def grey(mask: np.ndarray) -> np.ndarray:
    """(..., S, S, 3) uint8 mask → (..., S, S) uint8 luminance."""
    if mask.ndim == 3 and mask.dtype == np.uint8:  # one frame (the control loop): one cv2 call, ~3x faster
        return cv2.transform(mask, _GREY_ROW)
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
    plane = np.zeros((size, size), np.float32)
    rows, cols = box_slices(tuple(float(v) for v in box), size)
    plane[rows, cols] = 1.0
    return plane


@functools.lru_cache(maxsize=64)  # a goal stays put for many steps, a hidden target's last-seen box too
def box_slices(box: tuple[float, ...], size: int) -> tuple[slice, slice]:
    """The rows and columns of the pixels :func:`goal_plane` marks for ``box``: the same float32 operations on the
    pixels' centres. Each is one run, since ``|centre - c|`` falls and then rises along a row."""
    centres = (np.arange(size, dtype=np.float32) + np.float32(0.5)) / np.float32(size)
    cx, cy, w, h = (np.float32(v) for v in box)
    cols = np.flatnonzero(np.abs(centres - cx) <= w / np.float32(2))
    rows = np.flatnonzero(np.abs(centres - cy) <= h / np.float32(2))
    if len(cols) == 0 or len(rows) == 0:
        return slice(0, 0), slice(0, 0)
    return slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1)


def mask_plane(grey_masks: torch.Tensor, mask_input: str = "categories") -> torch.Tensor:
    """(..., S, S) uint8 grey masks → (..., S, S) float plane in [0, 1], as ``AGAPConfig.mask_input`` says."""
    if mask_input == "target":
        return (grey_masks == TARGET_GREY).float()
    return grey_masks.float() / 255.0


def target_boxes(grey_masks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, S, S) uint8 grey masks → each frame's target box (T, 4) float32 (cx, cy, w, h), normalised to the
    pixels' edges so that :func:`goal_plane` of it covers exactly the target's bounding pixels, and (T,) bool:
    the frame shows the target (its box is ``NO_BOX`` otherwise)."""
    target = grey_masks == TARGET_GREY
    size = np.float32(grey_masks.shape[-1])
    boxes = np.zeros((len(grey_masks), 4), np.float32)
    seen = target.any(axis=(1, 2))
    for axis, (c, w) in ((1, (0, 2)), (2, (1, 3))):  # x: any over the rows; y: any over the columns
        hit = target.any(axis=axis)[seen]  # (n, S): which columns (rows) hold target pixels
        first = hit.argmax(axis=1).astype(np.float32)
        last = (hit.shape[1] - hit[:, ::-1].argmax(axis=1)).astype(np.float32)  # one past the last
        boxes[seen, c] = (first + last) / np.float32(2) / size
        boxes[seen, w] = (last - first) / size
    return boxes, seen


def seen_weight(age: np.ndarray) -> np.ndarray:
    """The last-seen plane's value after ``age`` steps without the target (0: seen now): 1 halving every
    ``SEEN_HALF_LIFE`` steps; an infinite age (never seen) gives 0."""
    exponent = -np.asarray(age, np.float32) / np.float32(SEEN_HALF_LIFE)
    # 2 ** x in Python floats (libm's pow in double, rounded once to float32), not numpy's float32 exp2: numpy's
    # AVX-512 loops (SVML) put 255 of the ages 0-2000 one unit in the last place off its AVX2 loops (which give
    # these values), and the policy carries that bit into a trajectory (docs/leaderboard.md, session 32).
    if exponent.ndim == 0:  # acting: one age a step
        return np.float32(2.0 ** float(exponent))
    values = np.fromiter((2.0 ** e for e in exponent.ravel().tolist()), np.float64, exponent.size)
    return values.astype(np.float32).reshape(exponent.shape)


def last_seen(grey_masks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One episode's (T, S, S) grey masks → per frame the box of the last frame up to it that showed the target
    (T, 4) and the plane's value (T,) from the steps since (:func:`seen_weight`; 0 until it is first seen)."""
    boxes, seen = target_boxes(grey_masks)
    index = np.where(seen, np.arange(len(seen)), -1)
    last = np.maximum.accumulate(index) if len(index) else index  # the last frame with the target, or -1
    ever = last >= 0
    out = np.zeros_like(boxes)
    out[ever] = boxes[last[ever]]
    age = np.where(ever, np.arange(len(seen)) - last, np.inf)
    return out, seen_weight(age)


def turned_box(box: tuple[float, ...], degrees: float) -> tuple[float, ...]:
    """The normalised box ``box`` as the pinhole view shows the same bearing after the tracker turned ``degrees``
    to the right: its centre moves left (right for a left turn), clipped to the image's edge (so a target left
    behind the edge stays at that edge); its size and height stay."""
    cx, cy, w, h = box
    # math's, not numpy's, arctan and tan: numpy's AVX-512 loops round them otherwise than its AVX2 ones (libm's)
    bearing = math.degrees(math.atan((2.0 * cx - 1.0) * _HALF_VIEW_TAN)) - degrees
    bearing = min(max(bearing, -89.0), 89.0)
    cx = 0.5 + 0.5 * math.tan(math.radians(bearing)) / _HALF_VIEW_TAN
    return float(np.float32(min(max(cx, 0.0), 1.0))), cy, w, h


class LastSeen:
    """:func:`last_seen` one frame at a time, for acting: ``reset()`` at an episode start, then ``update(grey)``
    each step returns (box, value) as the training data have them. ``turned``: the box follows the turn
    commands passed to ``turn`` since the target was last seen (``memory_input="last-seen-turned"``)."""

    def __init__(self, turned: bool = False):
        self.turned = turned
        self.reset()

    def reset(self) -> None:
        self.box, self.age, self._turned_deg = NO_BOX, np.inf, 0.0  # box: as the mask last showed it

    def update(self, grey_mask: np.ndarray) -> tuple[tuple[float, ...], np.float32]:
        box = box_of(grey_mask == TARGET_GREY)[0]  # cv2's bounding rectangle: one frame in 4-10 µs here
        if box is not None:
            # Its float64 quotients of small integers round to target_boxes' float32 ones exactly (tested).
            self.box, self.age, self._turned_deg = tuple(float(np.float32(v)) for v in box), 0, 0.0
        else:
            self.age += 1
        if self.turned and self.age > 0 and self.box != NO_BOX:
            return turned_box(self.box, self._turned_deg), seen_weight(self.age)
        return self.box, seen_weight(self.age)

    def turn(self, angular_command: float) -> None:
        """The turn command taken after this step's ``update`` (the env's units: 1 turns right at full rate)."""
        if self.turned:
            self._turned_deg += TURN_DEG_PER_COMMAND * float(np.clip(angular_command, -1.0, 1.0))


def turned_last_seen(grey_masks: np.ndarray, turn_commands: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`last_seen` with the box turned (``LastSeen(turned=True)``): one episode's (T, S, S) grey masks and
    the turn command taken at each (T,) → (T, 4) boxes and (T,) values, frame by frame as acting makes them."""
    memory = LastSeen(turned=True)
    boxes, values = np.zeros((len(grey_masks), 4), np.float32), np.zeros(len(grey_masks), np.float32)
    for t, g in enumerate(grey_masks):
        boxes[t], values[t] = memory.update(g)
        memory.turn(turn_commands[t])
    return boxes, values


def planes(grey_masks: torch.Tensor, boxes: torch.Tensor, mask_input: str = "categories") -> torch.Tensor:
    """(..., S, S) uint8 grey masks and (..., 4) goal boxes → (..., 2, S, S) float input in [0, 1]."""
    size = grey_masks.shape[-1]
    return torch.stack([mask_plane(grey_masks, mask_input), goal_plane(boxes.float(), size)], dim=-3)


def network_input(goal_input: str, grey_masks: torch.Tensor, boxes: torch.Tensor, mask_input: str = "categories",
                  seen: tuple[torch.Tensor, torch.Tensor] | None = None):
    """The trunk's (planes, goal vector or None) for ``AGAPConfig.goal_input``: "image" draws the goal as a plane,
    "vector" passes the box's numbers beside a mask-only plane, "none" drops the goal. ``seen``: the last-seen
    boxes (..., 4) and values (...), drawn as a last plane (``memory_input="last-seen"``); None: no such plane."""
    if goal_input == "image":
        x, goal = planes(grey_masks, boxes, mask_input), None
    else:
        x, goal = mask_plane(grey_masks, mask_input).unsqueeze(-3), (boxes.float() if goal_input == "vector" else None)
    if seen is not None:
        seen_box, value = seen
        memory = goal_plane(seen_box.float(), grey_masks.shape[-1]) * value.float()[..., None, None]
        x = torch.cat([x, memory.unsqueeze(-3)], dim=-3)
    return x, goal


def network_input_np(goal_input: str, mask: np.ndarray, box, mask_input: str = "categories", seen=None,
                     grey_mask: np.ndarray | None = None):
    """:func:`network_input` of one env mask in NumPy: (P, S, S) float32 planes and a (4,) float32 goal vector or
    None; the same pixels and numbers as the torch version. ``seen``: one last-seen (box, value), or None;
    ``grey_mask``: the mask's :func:`grey`, if the caller has it already. The planes are a view of
    :func:`network_input_nhwc`'s array."""
    x, goal = network_input_nhwc(goal_input, mask, box, mask_input, seen, grey_mask)
    return x[0].transpose(2, 0, 1), goal


def network_input_nhwc(goal_input: str, mask: np.ndarray, box, mask_input: str = "categories", seen=None,
                       grey_mask: np.ndarray | None = None):
    """:func:`network_input_np` laid out as the convolutions read it (the control-loop path): (1, S, S, P), each
    pixel's planes side by side, so that ``torch.from_numpy(x).permute(0, 3, 1, 2)`` is
    ``networks.channels_last`` of the planes without its copy."""
    size, image_goal = mask.shape[0], goal_input == "image"
    g = grey(mask) if grey_mask is None else grey_mask
    x = np.zeros((1, size, size, 1 + image_goal + (seen is not None)), np.float32)
    x[0, :, :, 0] = cv2.LUT(g, _PLANE_OF_GREY[mask_input])  # a table of 256 values: faster than dividing each pixel
    if seen is not None:
        seen_box, value = seen
        rows, cols = box_slices(tuple(float(v) for v in seen_box), size)
        x[0, rows, cols, -1] = np.float32(value)  # the box's plane times its value, as network_input's product
    if not image_goal:
        return x, (np.asarray(box, dtype=np.float32) if goal_input == "vector" else None)
    rows, cols = box_slices(tuple(float(v) for v in box), size)
    x[0, rows, cols, 1] = 1.0
    return x, None
