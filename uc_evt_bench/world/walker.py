"""How people walk: between random destinations along planned paths, with turns, pauses and speed changes."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from uc_evt_bench.world.navigation import PathPlanner


@dataclass(frozen=True)
class WalkStyle:
    """Parameters of a person's walk; the nominal speed is chosen per episode."""

    turn_rate_dps: float = 240.0  # how fast the body turns towards the path [deg/s]
    pause_prob: float = 0.3  # chance of a pause on reaching a destination
    pause_s: tuple[float, float] = (0.5, 2.5)  # range of a pause's length [s]
    speed_factor: tuple[float, float] = (0.8, 1.2)  # speed changes: factor on the nominal speed, mean 1
    speed_segment_s: tuple[float, float] = (2.0, 6.0)  # how long one speed lasts [s]
    min_leg_m: float = 2.5  # destinations are at least this far away
    personal_space_m: float = 1.1  # people stop rather than walk closer than this to the tracker
    give_up_s: float = 2.0  # after waiting this long for the tracker, pick another destination


@dataclass
class Walker:
    """A walking person's state; ``step`` advances it by one control period."""

    x: float
    y: float
    yaw: float  # body heading [rad], counter-clockwise from +x
    nominal_speed_mps: float
    style: WalkStyle = field(default_factory=WalkStyle)
    stride_m: float = 1.4
    speed_mps: float = 0.0  # current speed (0 while paused)
    phase: float = 0.0  # gait phase [rad]
    path: list = field(default_factory=list)
    pause_left_s: float = 0.0
    factor: float = 1.0
    factor_left_s: float = 0.0
    waited_s: float = 0.0
    holding: bool = False  # standing still for someone else's reason (the target waiting for its follower)
    factor_cap: float | None = None  # while set, its speed factor is at most this (the target pacing its follower)
    gives_way_s: float | None = None  # set: having waited this long for the tracker, it takes a way leading away
    _blocker: tuple | None = None  # where the tracker stood when it last gave way

    def step(self, dt: float, planner: PathPlanner, rng: np.random.Generator, tracker_xy=None) -> None:
        """Advance one control period; ``tracker_xy`` is the robot people keep their distance from."""
        if self.holding:  # the walk's clocks (speed segment, pause) stop too: it resumes where it was
            self.speed_mps = 0.0
            return
        if self.factor_left_s <= 0.0:
            self.factor = float(rng.uniform(*self.style.speed_factor))
            self.factor_left_s = float(rng.uniform(*self.style.speed_segment_s))
        self.factor_left_s -= dt
        if self.pause_left_s > 0.0:
            self.pause_left_s -= dt
            self.speed_mps = 0.0
            return
        if not self.path:
            self._new_destination(planner, rng)
            if not self.path:
                self.speed_mps = 0.0
                return
        factor = self.factor if self.factor_cap is None else min(self.factor, self.factor_cap)
        self.speed_mps = self.nominal_speed_mps * factor
        budget = self.speed_mps * dt
        if tracker_xy is not None and self._would_crowd(tracker_xy, budget):
            self.speed_mps = 0.0
            self.waited_s += dt
            if self.waited_s >= (self.style.give_up_s if self.gives_way_s is None else self.gives_way_s):
                self.path, self.waited_s = [], 0.0
                self._blocker = None if self.gives_way_s is None else tuple(tracker_xy)
            return
        self.waited_s = 0.0
        moved = 0.0
        while budget > 1e-9 and self.path:
            wx, wy = self.path[0]
            d = math.hypot(wx - self.x, wy - self.y)
            if d <= budget:
                self.x, self.y = wx, wy
                self.path.pop(0)
                budget -= d
                moved += d
            else:
                self.x += (wx - self.x) / d * budget
                self.y += (wy - self.y) / d * budget
                moved += budget
                budget = 0.0
        if self.path:
            self._turn_towards(math.atan2(self.path[0][1] - self.y, self.path[0][0] - self.x), dt)
        elif rng.random() < self.style.pause_prob:
            self.pause_left_s = float(rng.uniform(*self.style.pause_s))
        self.phase = (self.phase + 2.0 * math.pi * moved / self.stride_m) % (2.0 * math.pi)

    def _would_crowd(self, tracker_xy, budget: float) -> bool:
        """Whether walking ``budget`` metres along the path ends inside the tracker's personal space, getting closer."""
        wx, wy = self.path[0]
        d = math.hypot(wx - self.x, wy - self.y)
        k = min(1.0, budget / d) if d > 0 else 0.0
        nx, ny = self.x + (wx - self.x) * k, self.y + (wy - self.y) * k
        now = math.hypot(self.x - tracker_xy[0], self.y - tracker_xy[1])
        after = math.hypot(nx - tracker_xy[0], ny - tracker_xy[1])
        return after < self.style.personal_space_m and after < now

    def _turn_towards(self, heading: float, dt: float) -> None:
        err = (heading - self.yaw + math.pi) % (2.0 * math.pi) - math.pi
        limit = math.radians(self.style.turn_rate_dps) * dt
        self.yaw += max(-limit, min(limit, err))

    def _new_destination(self, planner: PathPlanner, rng: np.random.Generator) -> None:
        # After giving up on the tracker in its way, a way whose first leg heads away from it: in a lane too narrow
        # to pass, any other way may lead past the tracker again, and the two would wait for each other for good.
        blocker, self._blocker, fallback = self._blocker, None, []
        for _ in range(10):
            goal = planner.random_free_point(
                rng, keep_out=lambda gx, gy: math.hypot(gx - self.x, gy - self.y) < self.style.min_leg_m)
            path = planner.plan((self.x, self.y), goal)
            if path and (blocker is None or (path[0][0] - self.x) * (self.x - blocker[0])
                         + (path[0][1] - self.y) * (self.y - blocker[1]) > 0.0):
                self.path = path
                return
            fallback = fallback or path or []
        self.path = fallback
