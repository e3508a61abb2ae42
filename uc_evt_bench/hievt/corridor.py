"""Does the mask show something on the straight walk to the target? Read from one view (not in the paper).

The planned oracle keeps 179 of 180 held-out unseen episodes where the same reflexes over AGAP keep 91: it leaves
the straight line to a target it still sees once something blocks that line (docs/agap.md, session 28). The
first thing a tracker that sees only the mask needs for that is to notice the block:

- ``straight_walk_blocked``: the ground between the tracker and the target's feet, as the camera sees it (the
  rows from the box's bottom edge, the feet, down to the image's bottom, 1.02 m ahead; in each row the columns of
  a corridor as wide as the base along the line to the feet). Any obstacle, wall or vehicle pixel in it stands
  on the straight walk. On an agent's own unseen-scene episodes it flags 72 % of the seen-target steps whose
  straight walk the map blocks, and 9 % of those it leaves free (docs/agap.md, session 29); what it misses is
  nearer than the image's bottom row, or a terrain step the mask draws as floor.
- ``BlockedWalkWatch``: that test over the views, with the footsteps chase's (session 29) hysteresis: blocked
  from the second blocked view in a row, clear again from the third clear one.
"""

from __future__ import annotations

import numpy as np

from uc_evt_bench.geometry import CAMERA_HEIGHT_M, FOCAL
from uc_evt_bench.hievt.blocked import IS_STRUCTURE

CORRIDOR_HALF_WIDTH_M = 0.30  # the base's radius


def corridor_spans(size: int, box) -> list[tuple[int, int, int]]:
    """(row, first column, column past the last) of the straight walk's corridor in a ``size``-pixel mask, from the
    row below the feet of the target seen in ``box`` (normalised (cx, cy, w, h)) down; empty when the feet are not
    below the horizon."""
    cx, cy, _w, h = box
    feet_row = cy + h / 2  # normalised, grows downward; the horizon is at 0.5 (the camera looks level)
    if feet_row <= 0.5:
        return []
    feet_depth = FOCAL * CAMERA_HEIGHT_M / (feet_row - 0.5)  # [m] along the optical axis
    feet_right = feet_depth * (cx - 0.5) / FOCAL  # [m], positive to the right
    # The box's bottom edge is one past the feet's last row (world.camera.box_of), so int(feet_row * size) is the
    # first ground row below them; the + 1 leaves that row out too, as hievt-search-map's board entry was run
    rows = np.arange(min(size - 1, int(feet_row * size)) + 1, size)
    depth = FOCAL * CAMERA_HEIGHT_M / ((rows + 0.5) / size - 0.5)
    keep = depth <= feet_depth
    rows, depth = rows[keep], depth[keep]
    right = feet_right * depth / feet_depth  # the line to the feet, at each row's depth
    first = np.maximum(0, ((0.5 + FOCAL * (right - CORRIDOR_HALF_WIDTH_M) / depth) * size).astype(int))
    last = np.minimum(size, np.ceil((0.5 + FOCAL * (right + CORRIDOR_HALF_WIDTH_M) / depth) * size).astype(int))
    return [(int(r), int(a), int(b)) for r, a, b in zip(rows, first, last) if b > a]


def straight_walk_blocked(mask: np.ndarray, box) -> bool:
    """Whether structure stands on the ground between the tracker and the feet of the target seen in ``box``
    (normalised (cx, cy, w, h)); False when the feet are not below the horizon or the corridor has no pixel."""
    structure = IS_STRUCTURE[mask[..., 1]]
    return any(structure[r, a:b].any() for r, a, b in corridor_spans(mask.shape[0], box))


class BlockedWalkWatch:
    """``reset()`` per episode, then ``update(mask, box)`` on every view with the target in it: whether the
    straight walk counts as blocked now. A view without the target (``box`` None) leaves the answer as it was."""

    CONFIRM, CLEAR = 2, 3  # blocked views in a row that make it blocked, clear ones that make it clear again

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self.blocked, self.blocked_views, self.clear_views = False, 0, 0

    def update(self, mask: np.ndarray, box) -> bool:
        if box is not None:
            seen_blocked = self.view_blocked(mask, box)
            self.blocked_views = self.blocked_views + 1 if seen_blocked else 0
            self.clear_views = 0 if seen_blocked else self.clear_views + 1
            if self.blocked_views >= self.CONFIRM:
                self.blocked = True
            if self.clear_views >= self.CLEAR:
                self.blocked = False
        return self.blocked

    def view_blocked(self, mask: np.ndarray, box) -> bool:
        """Whether this one view, with the target seen in ``box``, shows the straight walk blocked."""
        return straight_walk_blocked(mask, box)
