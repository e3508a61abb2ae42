"""Was the tracker's last forward command blocked? Read from the mask alone (``hievt-search``'s wall slide).

The camera sits on the tracker's pivot, so a tracker that only turned sees its previous view warped by the
rotation's homography K·R·K⁻¹, whatever the depth of each point. Where the still structure of the new view
(obstacles, walls, vehicles; people walk, so they are left out) matches that warp, the base did not move.
A view of distant structure changes little under a 10 cm move too, which is why a caller asks for several
still views in a row (measured in docs/agap.md).
"""

from __future__ import annotations

import functools
import math

import cv2
import numpy as np

from uc_evt_bench.geometry import FOCAL
from uc_evt_bench.world import categories

# The palette's green channel alone tells the six categories apart.
_GREEN = categories.PALETTE[:, 1]
if len(set(_GREEN.tolist())) != len(_GREEN):
    raise ImportError("the mask palette's green channel no longer names each category")
STRUCTURE = _GREEN[[categories.OBSTACLE, categories.WALL, categories.VEHICLE]]
MOVERS = _GREEN[[categories.TARGET, categories.PERSON]]
OUTSIDE = 1  # no category's code: pixels the turned view does not cover
STILL = 0.002  # at most this share of the still structure changed beyond the turn: the base did not move
MIN_STRUCTURE = 0.05  # a view with less structure than this (floor and sky) says nothing either way
# Lookup tables from a code to "is structure" / "is a mover or outside": a table lookup is ~10x np.isin.
IS_STRUCTURE = np.isin(np.arange(256), STRUCTURE)
_IS_LEFT_OUT = np.isin(np.arange(256), [*MOVERS, OUTSIDE])


@functools.lru_cache(maxsize=4)
def _intrinsics(size: int) -> tuple[np.ndarray, np.ndarray]:
    focal = FOCAL * size  # geometry's normalised focal length in pixels
    c = (size - 1) / 2
    k = np.array([[focal, 0.0, c], [0.0, focal, c], [0.0, 0.0, 1.0]])
    return k, np.linalg.inv(k)


def turned_view(codes: np.ndarray, right_turn_deg: float) -> np.ndarray:
    """``codes`` (square, one code per pixel) as the camera would see it after turning right by the angle."""
    size = codes.shape[0]
    k, k_inv = _intrinsics(size)
    s, co = math.sin(math.radians(right_turn_deg)), math.cos(math.radians(right_turn_deg))
    rotation = np.array([[co, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, co]])  # a point ahead moves to the left
    homography = k @ rotation @ k_inv
    return cv2.warpPerspective(np.ascontiguousarray(codes), homography, (size, size), flags=cv2.INTER_NEAREST,
                               borderMode=cv2.BORDER_CONSTANT, borderValue=OUTSIDE)


def unexplained_change(previous_mask: np.ndarray, mask: np.ndarray, right_turn_deg: float) -> tuple[float, float]:
    """(share of the still structure that changed beyond what the turn explains, that structure's share of the
    view); (1.0, 0.0) when no structure is in view."""
    predicted = turned_view(previous_mask[..., 1], right_turn_deg)
    now = mask[..., 1]
    still = (IS_STRUCTURE[predicted] | IS_STRUCTURE[now]) & ~_IS_LEFT_OUT[predicted] & ~_IS_LEFT_OUT[now]
    n = int(still.sum())
    if n == 0:
        return 1.0, 0.0
    return float(np.count_nonzero(predicted[still] != now[still])) / n, n / still.size


def looks_blocked(previous_mask: np.ndarray, mask: np.ndarray, right_turn_deg: float) -> bool:
    """The view after a forward command is the previous one turned, up to ``STILL``, with enough structure in
    view to tell (on a single step this also flags some moves towards distant structure)."""
    change, structure = unexplained_change(previous_mask, mask, right_turn_deg)
    return structure >= MIN_STRUCTURE and change < STILL


class BlockedMoveTest:
    """:func:`looks_blocked`, answering a repeat of its last question from memory: ``hievt-search``'s seek
    and slide share one and ask it the same question each step. The arrays are held, not just their ids, so
    an id cannot be reused while remembered."""

    def __init__(self):
        self._question: tuple | None = None
        self._answer = False

    def __call__(self, previous_mask: np.ndarray, mask: np.ndarray, right_turn_deg: float) -> bool:
        q = self._question
        if q is None or q[0] is not previous_mask or q[1] is not mask or q[2] != right_turn_deg:
            self._question = (previous_mask, mask, right_turn_deg)
            self._answer = looks_blocked(previous_mask, mask, right_turn_deg)
        return self._answer
