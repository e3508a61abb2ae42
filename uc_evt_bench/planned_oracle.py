"""The planned oracle: the paper's state PID in the open, a path round what stands between tracker and target.

``PlannedOracle`` is the feasibility check of the scenes (``scripts/scene_table.py --oracle planned``): can a tracker
keep the target for 500 steps? ``PIDUnlessHidden`` is a teacher for offline data (``data.collect --expert
pid-planned``): the paper's PID wherever it can see or walk straight to the target, the planned chase only while the
target is hidden behind something. ``PlannedAtTaskDistance`` is ``PlannedOracle`` at the instruction's distance: the
agent ``planned-oracle`` and the teacher of ``data.collect --expert planned-oracle``. All are privileged: they read
the world.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from uc_evt_bench.envs.tracking_env import ANGULAR_SCALE_DPS, DT_S, LINEAR_SCALE_MPS
from uc_evt_bench.oracle import StatePIDOracle
from uc_evt_bench.task import reward as rules
from uc_evt_bench.world.navigation import OccupancyGrid, PathPlanner, rasterise_box
from uc_evt_bench.world.tracker import PERSON_RADIUS_M, TRACKER_RADIUS_M


class PlannedOracle:
    """The state-PID oracle, but around obstacles: a check that the tracker can go wherever the target goes.

    Privileged (reads the world). While a straight walk joins tracker and target and the target is visible, it is
    the paper's state PID with its distance goal capped at 250 cm, and it turns at full rate once the target is more
    than 30° off-centre (the PID's bearing goal of up to ±25° would otherwise let a crossing target leave the 90°
    view). Otherwise it walks in the target's footsteps: from the latest of the target's positions of the last 15 s
    that it can walk straight to, along the rest of them (one per 0.3 s), the way round the target took. Where those
    are not free for it now (a car or a person on them), loop 2 m longer than the shortest way (which at 2.0 m/s
    leaves it behind) or it has just been stuck there, it takes a path planned over its free cells to where the
    target is, round the cars and the people on its way where they stand now (unless that is a long detour). Either
    way it drives full speed when the next waypoint is within 20° of its heading, slower as the heading error grows,
    turning at full rate towards the waypoint. It never steps within 1.02 m of the target (a collision is < 1 m in
    front), turning to the target instead, and once stuck twice within 2 s it backs out 0.5 m. It does not respect
    rho* beyond 250 cm, nor while it chases: it measures feasibility (can a tracker keep the target for 500 steps?),
    not the task.
    """

    privileged = True
    VIEW_KEEP_DEG = 30.0  # beyond this bearing the oracle turns at full rate to keep the target in view
    REPLAN_STEPS = 3  # Dijkstra over the whole grid every 3rd step (0.3 s) is enough at walking speed
    WAYPOINT_REACHED_M = 0.4
    FOLLOW_WITHIN_CM = 250.0  # the PID's distance goal is capped here: 6 m behind, a corner is out of reach in 5 s
    CLOSE_CM = 150.0  # nearer than this the oracle does not drive towards a target in front ...
    NEAREST_M = 1.02  # ... and it never steps this near a target, whatever its bearing (a collision is < 1 m)
    PEOPLE_NEAR_M = 3.0  # other people this near, standing on its way, are obstacles to plan round ...
    DETOUR_M = 4.0  # ... unless the way round them is this much longer than the way through
    STALL_STEPS, STRICT_STEPS = 3, 20  # 0.3 s pushing without moving; then 2 s of waypoints reached exactly
    TRAIL_STEPS, TRAIL_EVERY = 150, 3  # the target's footprints of the last 15 s, one waypoint per 0.3 s
    TRAIL_DETOUR_M = 2.0  # ... unless they loop this much longer than the planned way
    BACKUP_STEPS = 5  # stalled again in those 2 s: 0.5 s (0.5 m) backwards
    PLANNER = PathPlanner  # its planner's class

    def __init__(self, env):
        self.env, self.pid = env, StatePIDOracle()

    def reset(self, seed: int | None = None) -> None:
        """Call after ``env.reset``: the layout (and so the planner) may be new."""
        self.world = self.env.unwrapped.world
        self.pid.reset()
        self.planner = self.PLANNER(self.world.scene.grid, TRACKER_RADIUS_M)
        self._forget_the_chase()

    def _forget_the_chase(self) -> None:
        """A new episode's chase state: no path, no footprints, no stall."""
        self.path, self.replan, self.trail = [], 0, deque(maxlen=self.TRAIL_STEPS)
        self.last_xy, self.last_linear, self.stalled, self.strict, self.backing = None, 0.0, 0, 0, 0
        self.chasing = False  # whether the last action was the chase's (backing out, footsteps or a planned path)

    def keep_only_the_footsteps(self, target_xy) -> None:
        """A step someone else drives: the target's footsteps are kept for a later chase, which plans afresh, starts
        its stall watch anew and its PID from rest."""
        self.trail.append(target_xy)
        self.path, self.last_xy = [], None
        self.pid.reset()

    def act(self, observation, info) -> np.ndarray:
        if self.FOLLOW_WITHIN_CM is not None:
            info = {**info, "goal_rho": min(info["goal_rho"], self.FOLLOW_WITHIN_CM)}
        action = self.pid.act(observation, info)
        t, g, grid = self.world.tracker, self.world.target.walker, self.world.scene.grid
        # A waypoint near by counts as reached, so the tracker starts its turn early and slides round the corner. But
        # next to a wall the line to the next one may run into the wall: once a forward command has not moved the
        # tracker for STALL_STEPS, it re-plans and for STRICT_STEPS goes all the way to a waypoint that the next is
        # not in line of sight of.
        if self.stalled >= self.STALL_STEPS:
            # Stuck again within STRICT_STEPS of a re-plan (against a car that waits for the tracker beside its
            # front, or a person in a lane): back out first.
            self.backing = self.BACKUP_STEPS if self.strict else 0
            self.stalled, self.strict, self.path = 0, self.STRICT_STEPS, []
        self.strict = max(0, self.strict - 1)
        self.chasing = True
        if self.backing:
            self.backing -= 1
            self.last_xy = None
            return np.array([-1.0, 0.0], dtype=np.float32)
        start, goal = (t.x, t.y), (g.x, g.y)
        self.trail.append(goal)
        in_line = self._people_in_the_way(start, [goal])
        planner = self._planner_now(in_line)
        if info["target_visible"] and planner.line_is_walkable(grid.cell(t.x, t.y), grid.cell(g.x, g.y)):
            self.last_xy, self.chasing = None, False  # the stall watch covers path steps only
            if abs(info["theta"]) > self.VIEW_KEEP_DEG:
                action[1] = np.sign(info["theta"])
            return action
        if self.replan <= 0 or not self.path:
            # Once stuck, the planned way: the target's own may be where the tracker just jammed.
            planned = self._planned_route(start, goal, in_line, planner)
            trail = None if self.strict else self._trail_route(start, goal, planner)
            self.path = trail if trail and (not planned or _length(start, trail) <= _length(start, planned)
                                            + self.TRAIL_DETOUR_M) else planned
            self.replan = self.REPLAN_STEPS
        self.replan -= 1
        here = grid.cell(t.x, t.y)
        while (len(self.path) > 1 and math.hypot(self.path[0][0] - t.x, self.path[0][1] - t.y) < self.WAYPOINT_REACHED_M
               and (not self.strict or planner.line_is_walkable(here, grid.cell(*self.path[1])))):
            self.path.pop(0)
        if not self.path:  # the tracker stands where no path starts (pressed against an obstacle): face the target
            action[1] = np.sign(info["theta"])
            return action
        wx, wy = self.path[0]
        right_deg = -math.degrees((math.atan2(wy - t.y, wx - t.x) - t.yaw + math.pi) % (2 * math.pi) - math.pi)
        err = abs(right_deg)
        linear = 1.0 if err < 20 else 0.6 if err < 45 else 0.2 if err < 90 else 0.0
        if info["rho"] < self.CLOSE_CM:
            if abs(info["theta"]) <= rules.VIEW_HALF_ANGLE_DEG and info["target_visible"]:
                linear = 0.0  # a step closer could end the episode in a collision (only counted in front)
            elif planner.line_is_walkable(here, grid.cell(g.x, g.y)):
                linear, right_deg = 0.0, info["theta"]  # just beside the tracker, out of the view's angle: turn to it
        step_m = linear * LINEAR_SCALE_MPS * DT_S
        if math.dist((t.x + step_m * math.cos(t.yaw), t.y + step_m * math.sin(t.yaw)), (g.x, g.y)) < self.NEAREST_M:
            # Nor any step that ends this near it (the target may turn into view: a collision); it turns to the target
            # instead, as standing still facing a waypoint beside the target would wait out the loss limit.
            linear, right_deg = 0.0, info["theta"]
        turn_per_step = ANGULAR_SCALE_DPS * DT_S  # a full-rate command turns this much in one step
        self._watch_for_stall(linear)
        return np.array([linear, np.clip(right_deg / turn_per_step, -1.0, 1.0)], dtype=np.float32)

    def new_goal(self) -> None:
        """A goal switch (as a data teacher): restart the PID (no derivative kick); a chase under way goes on."""
        self.pid.reset()

    def _planned_route(self, start, goal, in_line, planner) -> list[tuple[float, float]]:
        """The shortest way to the target (``in_line``: the people on the straight walk; ``planner``: round them)."""
        # Round the cars and the people standing on the static path, where they stand now, unless that fails
        # (the target on the road, in a car's clearance) or is a long way round (someone in a narrow passage,
        # who will step aside): then over the static map, as they move on.
        static = self.planner.plan(start, goal)
        on_path = self._people_in_the_way(start, static or [goal])
        # The same people as on the line (often none, in Suburb just the cars): the same grid, no second build.
        around = (planner if on_path == in_line else self._planner_now(on_path)).plan(start, goal)
        if around and static and _length(start, around) > _length(start, static) + self.DETOUR_M:
            around = None
        return around or static or []

    def _trail_route(self, start, goal, planner) -> list[tuple[float, float]] | None:
        """Where the target walked, from its latest footprint the tracker can walk straight to.

        None when it can walk straight to none, or when a leg on from there is not free now.
        """
        grid, trail = self.world.scene.grid, list(self.trail)
        here = grid.cell(*start)
        for k in range(len(trail) - 1, -1, -2):
            if planner.line_is_walkable(here, grid.cell(*trail[k])):
                route = trail[k::self.TRAIL_EVERY]
                route += [goal] if route[-1] != goal else []
                people = self._people_in_the_way(start, route)
                now = self._planner_now(people) if people else planner  # the cars where they are now, too
                free = all(now.line_is_walkable(grid.cell(*a), grid.cell(*b)) for a, b in _legs(start, route))
                return route if free else None
        return None

    def _watch_for_stall(self, linear: float) -> None:
        """Count path steps whose forward command (at least half speed) did not move the tracker 2 cm."""
        t = self.world.tracker
        if self.last_xy is not None:
            moved = math.hypot(t.x - self.last_xy[0], t.y - self.last_xy[1]) > 0.02
            self.stalled = 0 if moved or self.last_linear < 0.5 else self.stalled + 1
        self.last_xy, self.last_linear = (t.x, t.y), linear

    def _people_in_the_way(self, start, path) -> list[tuple[float, float]]:
        """Other people within PEOPLE_NEAR_M of the tracker who stand on ``path`` (walked from ``start``)."""
        reach = TRACKER_RADIUS_M + PERSON_RADIUS_M
        legs = _legs(start, path)
        near = [(q.walker.x, q.walker.y) for q in self.world.people[1:]
                if math.dist((q.walker.x, q.walker.y), start) < self.PEOPLE_NEAR_M]
        return [xy for xy in near if any(segment_distance(xy, a, b) < reach for a, b in legs)]

    def _planner_now(self, people) -> PathPlanner:
        """The static map's planner, or one that also keeps clear of where the cars and ``people`` stand now."""
        grid, traffic = self.world.scene.grid, self.world.scene.traffic
        now = np.zeros(grid.shape, bool)
        if traffic is not None:
            now |= traffic.footprint(0.0)
        for xy in people:
            rasterise_box(grid, xy, (PERSON_RADIUS_M, PERSON_RADIUS_M), 0.0, mark=now)
        if not now.any():
            return self.planner
        grid_now = OccupancyGrid(grid.origin_m, grid.resolution_m, grid.blocked | now, grid.height_m, grid.max_step_m)
        return self.PLANNER(grid_now, TRACKER_RADIUS_M)  # 4 ms on Suburb's 170 x 170 grid


class PlannedAtTaskDistance(PlannedOracle):
    """``PlannedOracle`` holding the instruction's distance (rho* up to 600 cm) instead of following within 250 cm:
    the privileged agent ``planned-oracle``, a tracker that does the task and goes round what is in the way.

    On the held-out main seeds (``--episodes 20 --seed 7000000``) it kept 179 of the 180 unseen-scene episodes,
    as the 250 cm oracle did, with a higher AR (docs/scenes.md, "The planned oracle at the task's distance").
    """

    FOLLOW_WITHIN_CM = None


def segment_distance(p, a, b) -> float:
    """Distance from point ``p`` to the segment ``a``-``b``."""
    ax, ay = b[0] - a[0], b[1] - a[1]
    k = max(0.0, min(1.0, ((p[0] - a[0]) * ax + (p[1] - a[1]) * ay) / (ax * ax + ay * ay or 1.0)))
    return math.dist(p, (a[0] + k * ax, a[1] + k * ay))


def _legs(start, path) -> list:
    """The straight legs (a, b) of walking ``path`` from ``start``."""
    return list(zip([start] + list(path[:-1]), path))


def _length(start, path) -> float:
    return sum(math.dist(a, b) for a, b in _legs(start, path))


class PIDUnlessHidden(PlannedOracle):
    """The paper's state PID, and the planned chase only while the target is hidden with no straight walk to it.

    A teacher for offline data (not in the paper, whose teacher is the PID alone): where the PID can see the target,
    or could walk straight to it, it acts as the PID does, towards the goal in ``info`` (``goal_rho``,
    ``goal_theta``) and with the PID's own turn. Once the target is out of sight behind something (no target
    pixel, or outside the view, and no walkable straight line), it walks the target's footsteps or a planned path
    as ``PlannedOracle`` does, with no cap on the goal's distance. The PID alone drives straight at a hidden target
    and jams on what hides it: in the training room with tall furniture (``flexible_room_occluders``) it kept 11 of
    20 episodes at 1.0 m/s, this expert 19 (docs/agap.md, "A teacher that goes round what hides the target").
    """

    FOLLOW_WITHIN_CM = None  # the task's own distance goal, not the feasibility check's 250 cm

    def act(self, observation, info) -> np.ndarray:
        t, g, grid = self.world.tracker, self.world.target.walker, self.world.scene.grid
        start, goal = (t.x, t.y), (g.x, g.y)
        # Seen: no planner needed (the common case). Hidden: the same walkability test as the chase's own, people on
        # the line counted, so a hidden target with a straight walk to it stays the PID's.
        if info["target_visible"] or self._planner_now(self._people_in_the_way(start, [goal])).line_is_walkable(
                grid.cell(*start), grid.cell(*goal)):
            self.trail.append(goal)  # the footsteps a later chase walks
            self.path, self.last_xy = [], None  # a later chase plans afresh and starts its stall watch anew
            self.chasing = False
            return self.pid.act(observation, info)
        return super().act(observation, info)
