"""The tracker: a wheeled base driven kinematically (unicycle model) that obstacles and people block."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uc_evt_bench.world.navigation import OccupancyGrid

TRACKER_RADIUS_M = 0.3  # footprint of the base
PERSON_RADIUS_M = 0.25  # footprint of a person, for blocking
# Directions a blocked move tries, relative to the commanded one [rad], nearest first.
SLIDE_DIRECTIONS = [0.0] + [sign * math.radians(a) for a in (15, 30, 45, 60, 75) for sign in (1, -1)]


@dataclass
class Tracker:
    """Pose of the base: position [m] and heading [rad], counter-clockwise from +x."""

    x: float
    y: float
    yaw: float

    def drive(self, linear_mps: float, right_turn_dps: float, dt: float, grid: OccupancyGrid, blocked: np.ndarray,
              people_xy: list[tuple[float, float]]) -> bool:
        """Turn, then move by ``linear_mps·dt`` along the heading; a blocked move slides along the obstacle.

        Sliding: the first free direction within ±75° of the commanded one
        (nearest first), moving by the command's projection on it, as a
        compliant bumper would. Returns True when the commanded move was blocked.
        """
        self.yaw = (self.yaw - math.radians(right_turn_dps) * dt + math.pi) % (2 * math.pi) - math.pi
        step = linear_mps * dt
        if step == 0.0:
            return False
        for deviation in SLIDE_DIRECTIONS:
            length = step * math.cos(deviation)
            heading = self.yaw + deviation
            mx, my = length * math.cos(heading), length * math.sin(heading)
            if self._free(self.x + mx, self.y + my, grid, blocked, people_xy):
                self.x += mx
                self.y += my
                return deviation != 0.0
        return True

    def _free(self, x, y, grid: OccupancyGrid, blocked, people_xy) -> bool:
        i, j = grid.cell(x, y)
        if not grid.inside(i, j) or blocked[i, j]:
            return False
        ci, cj = grid.cell(self.x, self.y)
        if grid.inside(ci, cj) and abs(grid.height_m[i, j] - grid.height_m[ci, cj]) > grid.max_step_m:
            return False
        reach2 = (TRACKER_RADIUS_M + PERSON_RADIUS_M) ** 2
        for px, py in people_xy:
            d2 = (px - x) ** 2 + (py - y) ** 2
            # Never into a person; but the base may always back away from one that came too close.
            if d2 < reach2 and d2 < (px - self.x) ** 2 + (py - self.y) ** 2:
                return False
        return True
