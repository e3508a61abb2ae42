"""The mask colour code: one fixed colour per object category, the same in every scene."""

from __future__ import annotations

import numpy as np

BACKGROUND, TARGET, PERSON, OBSTACLE, WALL, VEHICLE = range(6)
NAMES = ("background", "target", "person", "obstacle", "wall", "vehicle")
BY_NAME = {name: code for code, name in enumerate(NAMES)}

# Target pixels are exactly white, as the paper's text-conditioned masks;
# floor and sky are background (black).
PALETTE = np.array([
    (0, 0, 0),        # background: floor, ground, sky
    (255, 255, 255),  # the target person
    (220, 60, 60),    # other people
    (60, 170, 60),    # furniture and other obstacles
    (110, 110, 110),  # walls
    (60, 90, 220),    # vehicles
], dtype=np.uint8)
