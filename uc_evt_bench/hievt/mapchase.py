"""The planned oracle's way round a block, run on what the masks tell (``hievt-search-map``; not in the paper).

Handed the steps from the moment the mask shows something on the straight walk to the target, and only while it
would go round (not its PID), the privileged planned oracle lifts ``hievt-search-progress`` from 90 to 154 of 180
held-out unseen episodes (docs/agap.md, session 30). ``MapChase`` runs the same ``PlannedOracle`` on a belief world
instead of the real one:

- obstacles and the tracker's pose from ``uc_evt_bench.hievt.maskmap.MaskMap``;
- the target where its last uncut box puts it (distance from the box's height, or from its top edge where its
  feet are hidden: structure just below the box, or the image's bottom; since session 53, docs/agap.md; the
  distance may grow by at most 0.35 m over the last box recorded, however many steps ago: a target seen again
  after a gap is pinned that near until the bound catches up), carried on at its velocity over the last 2 s seen
  (at most 2 m/s) for 3 s once hidden;
- no other people, no cars but those of the current view (in the map).

It drives while the corridor watch (``uc_evt_bench.hievt.corridor.BlockedWalkWatch``) says the straight walk is
blocked and the oracle goes round (its footsteps or a path over the map, re-planned every 0.3 s, its stall
backing); where the map shows the straight walk free, AGAP and the other reflexes keep the target.
"""

from __future__ import annotations

import math
from collections import deque
from types import SimpleNamespace

import numpy as np

from uc_evt_bench.geometry import bbox_to_polar, bbox_top_to_polar
from uc_evt_bench.hievt.blocked import IS_STRUCTURE
from uc_evt_bench.hievt.corridor import BlockedWalkWatch
from uc_evt_bench.hievt.maskmap import MaskMap
from uc_evt_bench.planned_oracle import PlannedOracle
from uc_evt_bench.world.navigation import PathPlanner
from uc_evt_bench.world.tracker import TRACKER_RADIUS_M


def feet_hidden(mask: np.ndarray, box) -> bool:
    """Whether the target in ``box`` (normalised (cx, cy, w, h)) stands with its feet out of sight: structure in the
    mask's row just below the box, within its columns, or the box reaching the image's bottom."""
    size = mask.shape[0]
    cx, cy, w, h = box
    below = int(round((cy + h / 2) * size))  # the box's bottom edge is one past its last row (world.camera.box_of)
    if below >= size:
        return True
    x0, x1 = int(round((cx - w / 2) * size)), int(round((cx + w / 2) * size))
    return bool(IS_STRUCTURE[mask[below, x0:x1, 1]].any())


def polar_from_box(mask: np.ndarray, box) -> tuple[float, float] | None:
    """The target's (rho cm, theta deg) from its box: from the box's height, or, with its feet hidden, from its top
    edge (a box cut short from below reads far: behind a shelf the estimate receded 35 cm a step while the target
    came nearer, and the chase drove past it; session 53)."""
    return bbox_top_to_polar(box) if feet_hidden(mask, box) else bbox_to_polar(box)


class BeliefPlannedOracle(PlannedOracle):
    """``PlannedOracle`` whose ``world`` and ``planner`` its owner sets (nothing is read from an env)."""

    def __init__(self):
        super().__init__(env=None)

    def reset(self, seed: int | None = None) -> None:
        self.pid.reset()
        self._forget_the_chase()


class MapChase:
    """``reset()`` per episode; each step ``action_for(mask, box, goal_rho_cm, goal_theta_deg)`` (None: leave it to
    the policy and the other reflexes), then ``moved(action)`` with the action taken. ``box_polar``: the step's box
    as (rho cm, theta deg) where it is whole, else None."""

    EDGE = 0.02  # a box this near the image's side or top is cut: its centre and height say little
    MAX_RECEDE_M = 0.35
    VELOCITY_STEPS = 20  # the target's velocity from its positions over the last 2 s seen (at least 0.5 s of them)
    CARRY_STEPS = 30  # a hidden target is carried on for 3 s
    MAX_STEP_M = 0.2  # 2 m/s

    def __init__(self, mask_map: MaskMap | None = None, planner: type[PathPlanner] = PathPlanner):
        """``mask_map``: the map to chase over (default: a new ``MaskMap``); ``planner``: its oracle's planner class
        (``SnappingPathPlanner`` plans from the nearest free cell where the tracker stands in the clearance band)."""
        self.map = mask_map if mask_map is not None else MaskMap()
        self.watch, self.oracle = BlockedWalkWatch(), BeliefPlannedOracle()
        self.oracle.PLANNER = planner
        self.map.on_shift.append(self._shifted)
        self.reset()

    def reset(self) -> None:
        self.map.reset()
        self.watch.reset()
        self.oracle.reset()
        self.target_xy, self.last_rho_m, self.planner_age, self.box_polar = None, None, math.inf, None
        self.seen, self.step, self.hidden_steps = deque(maxlen=self.VELOCITY_STEPS), 0, 0
        self.tracker, self.walker = SimpleNamespace(x=0.0, y=0.0, yaw=0.0), SimpleNamespace(x=0.0, y=0.0)
        self.oracle.world = SimpleNamespace(tracker=self.tracker, target=SimpleNamespace(walker=self.walker),
                                            scene=SimpleNamespace(grid=None, traffic=None), people=[None])

    def action_for(self, mask: np.ndarray, box, goal_rho_cm: float, goal_theta_deg: float) -> np.ndarray | None:
        self.map.observe(mask)
        self.step += 1
        # the box's distance and bearing, where it is whole (a cut box's centre and height say little)
        self.box_polar = None if box is None or self._cut(box) else polar_from_box(mask, box)
        if box is not None:
            self._record()
            self.hidden_steps = 0
        else:
            self._carry_on()
        blocked = self.watch.update(mask, box)
        if self.target_xy is None:
            return None
        oracle = self.oracle
        self.tracker.x, self.tracker.y, self.tracker.yaw = self.map.x, self.map.y, self.map.yaw
        self.walker.x, self.walker.y = self.target_xy
        if not blocked:
            self._walk_clear(mask, box, goal_rho_cm, goal_theta_deg)
            return None
        action = self._oracle_action(mask, box, goal_rho_cm, goal_theta_deg)
        return action if oracle.chasing else None

    def _walk_clear(self, mask: np.ndarray, box, goal_rho_cm: float, goal_theta_deg: float) -> None:
        """A step the straight walk is clear: the oracle keeps the footsteps and forgets its chase."""
        self.oracle.keep_only_the_footsteps(self.target_xy)
        self.planner_age = math.inf  # a later chase re-plans at once

    def _oracle_action(self, mask: np.ndarray, box, goal_rho_cm: float, goal_theta_deg: float) -> np.ndarray:
        """The oracle's action on the belief world (its map re-planned every ``REPLAN_STEPS``)."""
        oracle = self.oracle
        if self.planner_age >= oracle.REPLAN_STEPS:
            oracle.world.scene.grid = self.map.grid()
            oracle.planner = oracle.PLANNER(oracle.world.scene.grid, TRACKER_RADIUS_M)
            self.planner_age = 0
        self.planner_age += 1
        forward, right = self.map.to_tracker(*self.target_xy)
        rho, theta = math.hypot(forward, right) * 100, math.degrees(math.atan2(right, forward))
        if self.box_polar is not None:
            rho, theta = self.box_polar
        return oracle.act({"mask": mask}, {"rho": rho, "theta": theta, "target_visible": box is not None,
                                           "goal_rho": goal_rho_cm, "goal_theta": goal_theta_deg})

    def moved(self, action: np.ndarray) -> None:
        self.map.moved(action)

    def _cut(self, box) -> bool:
        cx, cy, w, h = box
        return cx - w / 2 < self.EDGE or cx + w / 2 > 1 - self.EDGE or cy - h / 2 < self.EDGE

    def _record(self) -> None:
        """The target where this step's whole box puts it (``box_polar``); a cut box moves nothing."""
        if self.box_polar is None:
            return
        rho_cm, theta_deg = self.box_polar
        rho_m = rho_cm / 100
        if self.last_rho_m is not None:
            rho_m = min(rho_m, self.last_rho_m + self.MAX_RECEDE_M)
        self.last_rho_m = rho_m
        t = math.radians(theta_deg)
        self.target_xy = self._clamped(self.map.to_map(rho_m * math.cos(t), rho_m * math.sin(t)))
        self.seen.append((self.step, self.target_xy))

    def _carry_on(self) -> None:
        """A hidden target walks on, at the velocity of its last positions seen."""
        self.hidden_steps += 1
        if self.target_xy is None or self.hidden_steps > self.CARRY_STEPS or len(self.seen) < 2:
            return
        (k0, a), (k1, b) = self.seen[0], self.seen[-1]
        if k1 - k0 < 5 or self.step - k1 > self.CARRY_STEPS + 1:
            return
        vx, vy = (b[0] - a[0]) / (k1 - k0), (b[1] - a[1]) / (k1 - k0)
        speed = math.hypot(vx, vy)
        if speed > self.MAX_STEP_M:
            vx, vy = vx * self.MAX_STEP_M / speed, vy * self.MAX_STEP_M / speed
        self.target_xy = self._clamped((self.target_xy[0] + vx, self.target_xy[1] + vy))

    def _clamped(self, xy) -> tuple[float, float]:
        """``xy`` moved into the map (a far target seen near its edge would fall off it)."""
        edge = self.map.CELLS * self.map.RES - 0.05
        return tuple(min(max(v, 0.05), edge) for v in xy)

    def _shifted(self, dx: float, dy: float) -> None:
        """The map moved by (dx, dy): so does everything kept in its frame; what falls off it is dropped."""
        if self.target_xy is not None:
            self.target_xy = self._clamped((self.target_xy[0] - dx, self.target_xy[1] - dy))
        self.seen = deque([(k, (x - dx, y - dy)) for k, (x, y) in self.seen], maxlen=self.VELOCITY_STEPS)
        oracle = self.oracle
        oracle.path = self._on_map((x - dx, y - dy) for x, y in oracle.path)
        oracle.trail = deque(self._on_map((x - dx, y - dy) for x, y in oracle.trail), maxlen=oracle.TRAIL_STEPS)
        if oracle.last_xy is not None:
            oracle.last_xy = (oracle.last_xy[0] - dx, oracle.last_xy[1] - dy)

    def _on_map(self, points) -> list[tuple[float, float]]:
        return [p for p in points if self._clamped(p) == p]
