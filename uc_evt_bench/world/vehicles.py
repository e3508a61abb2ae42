"""Moving vehicles: cars that drive closed lanes and stop for people and the tracker in their way.

Cars are kinematic: each keeps an arc position along its lane's polyline and
advances at its own speed unless a person, the tracker or the car ahead is
inside the zone in front of it. The tracker cannot drive into a car
(``footprint``); people do not plan around cars, cars wait for them instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from uc_evt_bench.world.navigation import OccupancyGrid, rasterise_box

STOP_AHEAD_M = 1.5  # a car stops when someone is this close in front of its bumper
STOP_SIDE_M = 0.6  # ... or this close beside its path


@dataclass(frozen=True)
class Lane:
    """A closed loop that ``count`` cars of ``kinds`` drive at speeds drawn from ``speed_mps``."""

    path: tuple[tuple[float, float], ...]  # corners of the loop, driven in order [m]
    count: int
    speed_mps: tuple[float, float]
    kinds: tuple[str, ...]  # furniture kinds (category "vehicle") the cars are drawn from

    @classmethod
    def from_dict(cls, raw: dict) -> "Lane":
        return cls(tuple(tuple(map(float, q)) for q in raw["path"]), int(raw["count"]),
                   tuple(map(float, raw["speed_mps"])), tuple(raw["kinds"]))

    def corridor(self, grid: OccupancyGrid, half_width_m: float) -> np.ndarray:
        """Cells within ``half_width_m`` of the lane's centre line."""
        mask = np.zeros(grid.shape, bool)
        pts = self.path + self.path[:1]
        for (x0, y0), (x1, y1) in zip(pts[:-1], pts[1:]):
            length = math.hypot(x1 - x0, y1 - y0)
            rasterise_box(grid, ((x0 + x1) / 2, (y0 + y1) / 2), (length / 2 + half_width_m, half_width_m),
                          math.atan2(y1 - y0, x1 - x0), mark=mask)
        return mask


@dataclass
class Car:
    body: int
    lane: int
    s: float  # arc position along the lane [m]
    speed_mps: float
    half: tuple[float, float]  # half length and half width of the footprint [m]
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0


class Traffic:
    """The scene's cars: ``start`` spreads them along their lanes, ``step`` drives them, ``footprint`` blocks."""

    def __init__(self, client: int, grid: OccupancyGrid, lanes, cars: list[Car]):
        self.client, self.grid, self.lanes, self.cars = client, grid, lanes, cars
        self._lengths = [_loop_length(lane.path) for lane in lanes]

    def start(self, rng: np.random.Generator, avoid_xy) -> None:
        """Evenly spaced cars with a random phase per lane, kept 3 m away from ``avoid_xy`` (people, tracker)."""
        avoid = np.asarray(avoid_xy, dtype=float).reshape(-1, 2)
        for k, lane in enumerate(self.lanes):
            mine = [c for c in self.cars if c.lane == k]
            length = self._lengths[k]
            for _ in range(50):
                phase = float(rng.uniform(0, length))
                for n, car in enumerate(mine):
                    car.s = (phase + n * length / len(mine)) % length
                    self._place(car)
                if all(np.min(np.hypot(avoid[:, 0] - c.x, avoid[:, 1] - c.y), initial=99.0) > 3.0 + c.half[0]
                       for c in mine):
                    break

    def step(self, dt: float, people_xy, tracker_xy) -> None:
        others = np.vstack([np.asarray(people_xy, dtype=float).reshape(-1, 2), np.asarray(tracker_xy, dtype=float)])
        for car in self.cars:
            move = car.speed_mps * dt
            if self._clear(car, others, move):
                car.s = (car.s + move) % self._lengths[car.lane]
                self._place(car)

    def footprint(self, pad_m: float) -> np.ndarray:
        """Cells that the cars, grown by ``pad_m``, cover now."""
        mask = np.zeros(self.grid.shape, bool)
        for car in self.cars:
            rasterise_box(self.grid, (car.x, car.y), (car.half[0] + pad_m, car.half[1] + pad_m), car.yaw, mark=mask)
        return mask

    def road(self) -> np.ndarray:
        """Cells where a person would stop a car: within ``STOP_SIDE_M`` of the widest car of each lane."""
        mask = np.zeros(self.grid.shape, bool)
        for k, lane in enumerate(self.lanes):
            widths = [car.half[1] for car in self.cars if car.lane == k]
            if widths:
                mask |= lane.corridor(self.grid, max(widths) + STOP_SIDE_M)
        return mask

    def _clear(self, car: Car, others: np.ndarray, move: float) -> bool:
        """No person, tracker or other car in the zone from the car's centre to ``STOP_AHEAD_M`` past its bumper."""
        c, s = math.cos(car.yaw), math.sin(car.yaw)
        cars_xy = np.array([[o.x, o.y] for o in self.cars if o is not car]).reshape(-1, 2)
        # Only what is ahead of the car's centre stops it: someone beside its rear half is not in its way, and
        # waiting for them could deadlock (the tracker cannot drive into the car that waits for it).
        zones = ((others, 0.0, car.half[0] + STOP_AHEAD_M + move, car.half[1] + STOP_SIDE_M),
                 (cars_xy, 0.0, 3 * car.half[0] + 2.0 + move, car.half[1] + 1.0))  # the car ahead: keep 2 m
        for pts, back, front, side in zones:
            dx, dy = pts[:, 0] - car.x, pts[:, 1] - car.y
            fwd, lat = c * dx + s * dy, -s * dx + c * dy
            if np.any((fwd > back) & (fwd < front) & (np.abs(lat) < side)):
                return False
        return True

    def _place(self, car: Car) -> None:
        lane = self.lanes[car.lane]
        car.x, car.y, car.yaw = _along(lane.path, car.s)
        z = self.grid.ground(car.x, car.y)
        p.resetBasePositionAndOrientation(car.body, [car.x, car.y, z], [0, 0, math.sin(car.yaw / 2),
                                                                        math.cos(car.yaw / 2)],
                                          physicsClientId=self.client)


def _loop_length(path) -> float:
    pts = list(path) + [path[0]]
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts[:-1], pts[1:]))


def _along(path, s: float) -> tuple[float, float, float]:
    """(x, y, heading) at arc length ``s`` along the closed polyline."""
    pts = list(path) + [path[0]]
    for a, b in zip(pts[:-1], pts[1:]):
        seg = math.hypot(b[0] - a[0], b[1] - a[1])
        if s <= seg:
            k = s / seg if seg else 0.0
            return a[0] + k * (b[0] - a[0]), a[1] + k * (b[1] - a[1]), math.atan2(b[1] - a[1], b[0] - a[0])
        s -= seg
    a, b = pts[-2], pts[-1]
    return b[0], b[1], math.atan2(b[1] - a[1], b[0] - a[0])
