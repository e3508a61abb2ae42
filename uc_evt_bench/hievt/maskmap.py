"""An obstacle map made from the masks alone, and where the tracker stands on it (``hievt-search-map``; not in
the paper).

The planned oracle goes round what blocks the straight walk by reading the world: its obstacles, the tracker's
pose and the target's position. ``MaskMap`` makes the first two from what the agent has, the mask and its own
commands (docs/agap.md, "The planned oracle over what the masks tell"):

- Each view is back-projected onto a level floor (the camera 1.0 m up, looking level): in each image column the
  nearest obstacle or wall pixel below the horizon is the obstacle's foot, at the depth of its row; the floor rows
  below it are free. Cells of 0.1 m count the evidence (+4 a foot, -1 a free sight line, within ±12) and fade by
  one count a second, as dead reckoning drifts. Vehicles drive on and people walk: they hide what stands behind
  them and are not mapped, but a vehicle's near face and 1 m behind it count as blocked for the current view.
  Nothing nearer than the bottom row's floor (1.02 m) is seen, so nothing there is cleared; depth is too coarse
  to map beyond 4 m. Where the ground is not level, feet read at the wrong distance (1.1-1.2 m off at the median
  in ModularOldTown and BrassGardens, measured with the true pose).
- The pose is dead-reckoned by the env's own rule (``Tracker.drive``: turn, then move; a blocked move slides
  along the first free direction within 75°), over the mapped obstacles grown by 0.45 m: the env grows its
  0.2 m grid by the base's 0.3 m, which reaches up to about that far.
- The map is 30 m square in the frame the episode started in, shifted by whole cells to keep the tracker within
  8 m of its middle; ``on_shift`` callbacks move whatever else is kept in that frame.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from uc_evt_bench.envs.tracking_env import ANGULAR_SCALE_DPS, DT_S, LINEAR_SCALE_MPS
from uc_evt_bench.geometry import CAMERA_HEIGHT_M, FOCAL
from uc_evt_bench.hievt.blocked import MOVERS
from uc_evt_bench.world import categories
from uc_evt_bench.world.navigation import OccupancyGrid
from uc_evt_bench.world.tracker import SLIDE_DIRECTIONS, TRACKER_RADIUS_M

_GREEN = categories.PALETTE[:, 1]  # the category codes (blocked.py checks they are unique)
IS_STILL = np.isin(np.arange(256), _GREEN[[categories.OBSTACLE, categories.WALL]])  # mapped
IS_VEHICLE = np.isin(np.arange(256), _GREEN[[categories.VEHICLE]])
IS_HIDING = np.isin(np.arange(256), [*MOVERS, _GREEN[categories.VEHICLE]])  # hide what is behind, not mapped


class MaskMap:
    """``reset()`` per episode; each step ``observe(mask)``, then ``moved(action)`` with the action taken.

    ``x``, ``y`` [m] and ``yaw`` [rad, counter-clockwise] are the tracker's pose in the map's frame; cell (i, j)
    covers x in [i·RES, (i+1)·RES).
    """

    RES = 0.1
    CELLS = 300  # 30 m square
    RECENTRE_M = 8.0
    MAX_RANGE_M = 4.0
    FOOT, SIGHT, CAP = 4, 1, 12  # evidence added by a foot, taken by a free sight line; its bound
    FADE_EVERY = 10  # steps (1 s) per count faded
    CAR_DEPTH_M = 1.0
    BLOCK_RADIUS_M = 0.45

    def __init__(self):
        self.on_shift: list[Callable[[float, float], None]] = []
        self.reset()

    def reset(self) -> None:
        self.score = np.zeros((self.CELLS, self.CELLS), np.int16)  # > 0: an obstacle
        self.cars = np.zeros((self.CELLS, self.CELLS), bool)  # vehicles in the last view
        self.x = self.y = self.CELLS * self.RES / 2
        self.yaw, self.views, self._rays = 0.0, 0, None

    def to_map(self, forward: float, right: float) -> tuple[float, float]:
        """A point ``forward`` ahead and ``right`` to the right of the tracker [m], in the map's frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return self.x + forward * c + right * s, self.y + forward * s - right * c

    def to_tracker(self, x: float, y: float) -> tuple[float, float]:
        """The inverse of :meth:`to_map`: (forward, right) [m]."""
        dx, dy = x - self.x, y - self.y
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return dx * c + dy * s, dx * s - dy * c

    def blocked(self) -> np.ndarray:
        """The cells an obstacle or a vehicle of the last view stands on."""
        return (self.score > 0) | self.cars

    def grid(self) -> OccupancyGrid:
        """The map as the planner's grid (level: the mask tells no heights)."""
        blocked = self.blocked()
        return OccupancyGrid((0.0, 0.0), self.RES, blocked, np.zeros(blocked.shape, np.float32), math.inf)

    def observe(self, mask: np.ndarray) -> None:
        size = mask.shape[0]
        if self._rays is None or self._rays[0] != size:
            v = (np.arange(size) + 0.5) / size - 0.5  # below the horizon: > 0
            depth = np.where(v > 0, FOCAL * CAMERA_HEIGHT_M / np.maximum(v, 1e-9), np.inf)  # the floor's, [m]
            self._rays = (size, depth, ((np.arange(size) + 0.5) / size - 0.5) / FOCAL)  # right per metre ahead
        _, depth, slope = self._rays
        below = slice(size // 2, size)
        codes = mask[below, :, 1]
        still_row = lowest_row(IS_STILL[codes], size)
        hiding_row = lowest_row(IS_HIDING[codes] | np.all(mask[below] == 255, axis=-1), size)
        self._mark_vehicles(lowest_row(IS_VEHICLE[codes], size), depth, slope, size)
        foot = (still_row >= 0) & (still_row > hiding_row)  # an obstacle's foot, nearer than anything hiding it
        seen = still_row != size - 1  # in the bottom row it is nearer than the floor in view: depth unknown
        # The floor in view: below a foot up to the next row's depth, else up to what hides it, else to range.
        next_row = np.minimum(still_row + 1, size - 1)
        reach = np.where(foot, depth[next_row], np.where(hiding_row >= 0, depth[hiding_row], np.inf))
        reach = np.minimum(reach, self.MAX_RANGE_M)
        nearest = depth[size - 1]
        along = nearest + np.arange(int(math.ceil((self.MAX_RANGE_M - nearest) / (self.RES / 2)))) * (self.RES / 2)
        cols = np.nonzero(seen)[0]
        free = along[None, :] < reach[cols, None]
        forward = np.broadcast_to(along[None, :], free.shape)[free]
        self._add(forward, forward * slope[np.repeat(cols, free.sum(axis=1))], -self.SIGHT)
        feet = cols[foot[cols] & (depth[still_row[cols]] <= self.MAX_RANGE_M)]
        ahead = depth[still_row[feet]] + self.RES / 2
        self._add(ahead, ahead * slope[feet], self.FOOT)
        self.views += 1
        if self.views % self.FADE_EVERY == 0:
            np.subtract(self.score, np.sign(self.score).astype(np.int16), out=self.score)
        ci, cj, k = int(self.x / self.RES), int(self.y / self.RES), int(TRACKER_RADIUS_M / self.RES)
        here = self.score[max(0, ci - k):ci + k + 1, max(0, cj - k):cj + k + 1]  # the tracker stands there
        np.minimum(here, 0, out=here)

    def moved(self, action: np.ndarray) -> None:
        """Turn, then move by ``action``; a move into the map's obstacles slides as the env's base does."""
        forward = float(np.clip(action[0], -1, 1)) * LINEAR_SCALE_MPS * DT_S
        turn = math.radians(float(np.clip(action[1], -1, 1)) * ANGULAR_SCALE_DPS * DT_S)
        self.yaw = (self.yaw - turn + math.pi) % (2 * math.pi) - math.pi
        if forward == 0.0:
            return
        for deviation in SLIDE_DIRECTIONS:  # the env's own, nearest the command first
            length = forward * math.cos(deviation)
            x = self.x + length * math.cos(self.yaw + deviation)
            y = self.y + length * math.sin(self.yaw + deviation)
            if self._free_at(x, y):
                self.x, self.y = x, y
                break
        self._recentre()

    def _cells(self, forward: np.ndarray, right: np.ndarray) -> np.ndarray:
        """The flat indices of the map cells the points (tracker frame [m]) fall in, those off the map left out."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        i = ((self.x + forward * c + right * s) / self.RES).astype(int).ravel()
        j = ((self.y + forward * s - right * c) / self.RES).astype(int).ravel()
        inside = (i >= 0) & (i < self.CELLS) & (j >= 0) & (j < self.CELLS)
        return i[inside] * self.CELLS + j[inside]

    def _add(self, forward: np.ndarray, right: np.ndarray, count: int) -> None:
        """Add ``count`` once to each cell the points (tracker frame) fall in, within ±CAP."""
        if not len(forward):
            return
        cells = np.unique(self._cells(forward, right))
        flat = self.score.reshape(-1)
        flat[cells] = np.clip(flat[cells] + count, -self.CAP, self.CAP)

    def _mark_vehicles(self, row: np.ndarray, depth: np.ndarray, slope: np.ndarray, size: int) -> None:
        self.cars[:] = False
        cols = np.nonzero((row >= 0) & (row < size - 1))[0]
        cols = cols[depth[row[cols]] <= self.MAX_RANGE_M]
        if not len(cols):
            return
        along = depth[row[cols]][:, None] + np.arange(0.0, self.CAR_DEPTH_M + 0.01, self.RES)[None, :]
        self.cars.reshape(-1)[self._cells(along, along * slope[cols][:, None])] = True

    def _free_at(self, x: float, y: float) -> bool:
        """No mapped obstacle (or vehicle in view) within BLOCK_RADIUS_M of (x, y)."""
        i, j, k = int(x / self.RES), int(y / self.RES), int(math.ceil(self.BLOCK_RADIUS_M / self.RES))
        if not (k <= i < self.CELLS - k and k <= j < self.CELLS - k):
            return True
        near = self._blocked_window(i, j, k)
        if not near.any():
            return True
        di, dj = np.nonzero(near)
        dx, dy = (di + i - k + 0.5) * self.RES - x, (dj + j - k + 0.5) * self.RES - y
        return not np.any(dx * dx + dy * dy < self.BLOCK_RADIUS_M ** 2)

    def _blocked_window(self, i: int, j: int, k: int) -> np.ndarray:
        return (self.score[i - k:i + k + 1, j - k:j + k + 1] > 0) | self.cars[i - k:i + k + 1, j - k:j + k + 1]

    def _recentre(self) -> None:
        mid = self.CELLS * self.RES / 2
        if abs(self.x - mid) < self.RECENTRE_M and abs(self.y - mid) < self.RECENTRE_M:
            return
        di, dj = int(round((self.x - mid) / self.RES)), int(round((self.y - mid) / self.RES))
        self.score = shifted_cells(self.score, di, dj)
        self.cars[:] = False
        dx, dy = di * self.RES, dj * self.RES
        self.x, self.y = self.x - dx, self.y - dy
        for moved_by in self.on_shift:
            moved_by(dx, dy)


def shifted_cells(cells: np.ndarray, di: int, dj: int) -> np.ndarray:
    """``cells`` moved by (-di, -dj): what stood at cell (i, j) now stands at (i - di, j - dj); zeros come in."""
    n, m = cells.shape
    out = np.zeros_like(cells)
    out[max(0, -di):min(n, n - di), max(0, -dj):min(m, m - dj)] = \
        cells[max(0, di):min(n, n + di), max(0, dj):min(m, m + dj)]
    return out


def lowest_row(pixels: np.ndarray, size: int) -> np.ndarray:
    """Per column of the lower half ``pixels``, the image row of its lowest True pixel, or -1."""
    lowest = pixels.shape[0] - 1 - np.argmax(pixels[::-1], axis=0)
    return np.where(pixels.any(axis=0), lowest + size - pixels.shape[0], -1)
