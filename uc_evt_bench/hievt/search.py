"""A search reflex for a target that left the view through a side of the image.

AGAP sees only the mask, so once the target has gone out of the side of the view it has nothing to steer by
but its LSTM's memory. Measured on held-out seeds at 2.0 m/s, the shipped policy then turns at 0.6–0.9 of
full rate and keeps driving forward, where the privileged teacher turns at full rate; it loses the target in
most such episodes. The reflex stops and turns at full rate towards the side where the target left, until
it is back in the mask (turning while the policy drives on gained nothing). A target hidden mid-image
(behind an obstacle or a person) is left to AGAP. docs/agap.md has the measurements.
"""

from __future__ import annotations

import numpy as np

from uc_evt_bench.world.camera import target_box


class ExitSearch:
    """``reset()`` per episode, then ``action(mask)`` each step: the reflex's action, or None to let AGAP act."""

    def __init__(self, edge: float = 0.15):
        if not 0.0 < edge < 0.5:
            raise ValueError(f"edge must be a fraction of the image width in (0, 0.5), got {edge!r}")
        self.edge = edge
        self.reset()

    def reset(self) -> None:
        self.side, self.exited = 1.0, False

    def action(self, mask: np.ndarray) -> np.ndarray | None:
        box = target_box(mask)
        if box is not None:
            cx, _cy, w, _h = box
            self.side = 1.0 if cx >= 0.5 else -1.0  # positive action[1] turns right
            self.exited = cx - w / 2 < self.edge or cx + w / 2 > 1.0 - self.edge
            return None
        if not self.exited:
            return None
        return np.array([0.0, self.side], dtype=np.float32)
