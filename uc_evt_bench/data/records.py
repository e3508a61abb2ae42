"""What one recorded step holds: the goal box, the IoU reward of equation 4 and the dataset's spaces."""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from uc_evt_bench.geometry import Box, bbox_iou, clip_bbox, polar_to_bbox

NO_BOX = (math.nan, math.nan, math.nan, math.nan)  # how a step without target pixels stores its target box


def goal_box(rho_cm: float, theta_deg: float) -> Box:
    """The spatial goal at image level: where a reference person at (rho*, theta*) appears, clipped to the image."""
    return clip_bbox(polar_to_bbox(rho_cm, theta_deg))


def iou_reward(goal: Box, target_bbox: Box | None) -> float:
    """Equation 4: r = IoU(goal box, target box from the mask); 0 when the target is not in the mask."""
    return 0.0 if target_bbox is None else bbox_iou(goal, target_bbox)


def observation_space(obs_size: int) -> spaces.Dict:
    """The dataset's observation: the env's mask (uint8, stored losslessly) and the goal box (cx, cy, w, h)."""
    return spaces.Dict({
        "mask": spaces.Box(0, 255, (obs_size, obs_size, 3), np.uint8),
        "goal_box": spaces.Box(0.0, 1.0, (4,), np.float32),
    })


# Per-observation infos (one row per observation, the reset one included, like Minari's DataCollector):
INFO_KEYS = (
    "rho",            # target distance [cm], ground truth
    "theta",          # target bearing [deg], negative = left
    "goal_rho",       # the goal in force rho* [cm]
    "goal_theta",     # the goal in force theta* [deg]
    "iou",            # IoU(goal box, target box) of this observation: the auxiliary regression target
    "target_bbox",    # (cx, cy, w, h) from the mask, NaN when the target has no pixels
    "target_visible",  # the env's visibility test
    "random_action",  # whether the action taken from this observation was a noise action (False on the last)
)
