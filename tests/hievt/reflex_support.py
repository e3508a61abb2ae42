"""Helpers of the reflex tests."""

import numpy as np

from uc_evt_bench.hievt.blocked import turned_view
from uc_evt_bench.world.categories import PALETTE, WALL


def blocked_view_after(mask: np.ndarray, right_turn_deg: float) -> np.ndarray:
    """What a tracker that only turned by the angle sees of a view of walls: its view turned, nothing else (the
    new edge pixels floor)."""
    codes = turned_view(mask[..., 1], right_turn_deg)
    return np.where((codes == PALETTE[WALL, 1])[..., None], PALETTE[WALL], 0).astype(np.uint8)
