"""Reflexes over AGAP for what the mask alone does not tell it (``hievt-search``; not in the paper).

AGAP sees only the mask, so once the target is out of it the policy has nothing to steer by but its LSTM's
memory. Four reflexes, and a fifth that only ``hievt-search-progress`` uses, each measured on held-out
seeds (docs/agap.md):

- ``ExitSearch``: a target that left through a side of the image. Measured at 2.0 m/s, the shipped policy
  then turns at 0.6–0.9 of full rate and keeps driving forward, where the privileged teacher turns at full
  rate. The reflex turns at full rate towards that side until the target is back in the mask, backing away
  for the first 1.5 s (turning while the policy drives on gained nothing). A target that leaves close by
  goes round the tracker faster than it can turn (a 1 m/s walker 1.3 m off sweeps 44°/s, the tracker turns
  30°/s); backing at 1 m/s swings a bearing of 45° back by a further 31°/s at that range.
- ``HiddenTargetSeek``: a target hidden mid-image, behind an obstacle or a person. In the unseen scenes it
  waits there, just past the edge of what hid it; the reflex walks to where it was last seen and on.
- ``keep_in_range``: never back away from a target farther than the farthest goal (600 cm), and never drive
  at one nearer than 150 cm. In the open scenes the shipped policy sometimes backs off a receding target
  until it is past the 750 cm visibility range; beyond every goal distance the right way is always forward.
  And it sometimes drives on at full speed into a target it sees 1.2–1.5 m ahead, until the env ends the
  episode for a collision (100 cm); short of the nearest goal (200 cm) the right way is always back.
- ``WallSlide``: a tracker pressed square against an obstacle. The base slides along an obstacle met at up
  to 75° off its face, not one met head-on, and the policy, which cannot tell a blocked view from a still
  one, drives into it for good. Once three forward commands in a row left the view unchanged beyond what
  the turn explains (``uc_evt_bench.hievt.blocked``) while the target is out of the mask, the reflex drives
  on turning at full rate towards the target's side for 1.5 s: the base turns 3° a step and starts to
  slide once 15° off the face. (Overriding the policy while it sees the target cost FlexibleRoom episodes,
  except for a target seen beyond the farthest goal, 600 cm: held behind a low obstacle, the tracker slides
  after six still views.)

- ``ProgressTest`` (``hievt-search-progress`` only): a tracker that drove 2 s at full speed at a target it
  saw ahead, with an obstacle within about 1 m in front all along, while the target's distance grew, made
  no headway: the slide starts without waiting for still views, towards the side where that obstacle ends
  nearer the middle of the view. The blocked-move test flags only 15 % of the forward steps on which the
  tracker did not move (docs/agap.md, session 13); this test reads the target instead.

``SearchReflexes`` chains them for the agent.
"""

from __future__ import annotations

import math

import numpy as np

from uc_evt_bench.envs.tracking_env import ANGULAR_SCALE_DPS, DT_S, LINEAR_SCALE_MPS
from uc_evt_bench.geometry import bbox_to_polar
from uc_evt_bench.hievt.blocked import IS_STRUCTURE, BlockedMoveTest
from uc_evt_bench.task.goals import RHO_RANGE_CM
from uc_evt_bench.world.camera import target_box


def turn_command_deg(action: np.ndarray) -> float:
    """How far ``action`` turns the tracker in one step [deg, positive right]."""
    return float(np.clip(action[1], -1, 1)) * ANGULAR_SCALE_DPS * DT_S


class ExitSearch:
    """``reset()`` per episode, then ``action(mask)`` each step: the reflex's action, or None to let AGAP act.

    It backs away on every exit, not only close ones: the box gives no usable distance then (a sliver at the
    side; up close, cut by the top and bottom of the image too). Backing on exits judged close from the last
    uncut box won 2 of 8 FlexibleRoom losses on held-out seeds, backing on all of them 4 (docs/agap.md).
    Backing 1.0, 1.5 or 2.0 s did equally there; 1.5 s won one more speed-protocol episode than 1.0 s.
    """

    def __init__(self, edge: float = 0.15, back_steps: int = 15):
        if not 0.0 < edge < 0.5:
            raise ValueError(f"edge must be a fraction of the image width in (0, 0.5), got {edge!r}")
        if isinstance(back_steps, bool) or not isinstance(back_steps, int) or back_steps < 0:
            raise ValueError(f"back_steps must be a whole number of steps >= 0, got {back_steps!r}")
        self.edge, self.back_steps = edge, back_steps
        self.reset()

    def reset(self) -> None:
        self.side, self.exited, self.backing = 1.0, False, 0

    def action(self, mask: np.ndarray) -> np.ndarray | None:
        return self.action_for(target_box(mask))

    def action_for(self, box) -> np.ndarray | None:
        """:meth:`action` from the mask's target box (None: no target pixels)."""
        if box is not None:
            cx, _cy, w, _h = box
            self.side = 1.0 if cx >= 0.5 else -1.0  # positive action[1] turns right
            self.exited = cx - w / 2 < self.edge or cx + w / 2 > 1.0 - self.edge
            self.backing = self.back_steps if self.exited else 0
            return None
        if not self.exited:
            return None
        if self.backing > 0:
            self.backing -= 1
            return np.array([-1.0, self.side], dtype=np.float32)
        return np.array([0.0, self.side], dtype=np.float32)


class HiddenTargetSeek:
    """Walk to where a target hidden mid-image was last seen, then on the way it was walking.

    In the unseen scenes a target that has been out of sight for 1 s stands still until it is seen again,
    usually just past the edge of whatever hid it. The reflex keeps the target's last positions, from its box
    (distance from the box's height, bearing from its centre), in the tracker's frame by dead reckoning on its
    own commands, and drives to the last one and then 1.5 m further along the target's last heading. It gives
    up when stuck or after 8 s. Measured on held-out seeds (docs/agap.md). A target that left through a side
    of the image is ExitSearch's.
    """

    REACHED_M = 0.8  # a waypoint this near counts as reached
    BEYOND_M = 1.5  # the second waypoint, past the last-seen point along the target's heading
    MAX_STEPS = 80  # give up after 8 s
    HISTORY = 5  # frames over which the target's heading is measured
    # A box cut off by an occluder (the head above a container) is short, so its height puts the target far
    # beyond where it is. The distance may grow by at most this per step (a 2.4 m/s target, a 1 m/s retreat).
    MAX_RECEDE_M = 0.35
    STILL_PIXELS = 0.02  # a forward command after which fewer mask pixels than this changed did not move us ...
    STRUCTURE_PIXELS = 0.05  # ... if at least this share of the view is not floor or sky
    STUCK_STEPS = 3

    def __init__(self, blocked_test: BlockedMoveTest | None = None):
        self._looks_blocked = blocked_test or BlockedMoveTest()
        self.reset()

    def reset(self) -> None:
        self.seen: list[tuple[float, float]] = []  # the target's last positions, tracker frame (x forward, y right) [m]
        self.hidden, self.since_seen, self.stuck, self.waypoints = 0, 0, 0, []
        self._last_mask, self._last_forward, self._last_turn_deg = None, 0.0, 0.0

    def action(self, mask: np.ndarray, exited: bool) -> np.ndarray | None:
        """The reflex's action for this step, or None to leave it to the policy; then call :meth:`moved`."""
        return self.action_for(mask, target_box(mask), exited)

    def action_for(self, mask: np.ndarray, box, exited: bool) -> np.ndarray | None:
        """:meth:`action` with the mask's target box already found (None: no target pixels)."""
        self._undo_a_blocked_move(mask)
        if box is not None:
            rho_cm, theta_deg = bbox_to_polar(box)
            rho_m = rho_cm / 100
            if self.seen:
                rho_m = min(rho_m, math.hypot(*self.seen[-1]) + self.MAX_RECEDE_M * (self.since_seen + 1))
            t = math.radians(theta_deg)
            self.seen = (self.seen + [(rho_m * math.cos(t), rho_m * math.sin(t))])[-self.HISTORY:]
            self.hidden, self.since_seen, self.waypoints = 0, 0, []
            return None
        self.hidden += 1
        self.since_seen += 1
        if exited or not self.seen or self.hidden > self.MAX_STEPS or self.stuck >= self.STUCK_STEPS:
            return None
        if self.hidden == 1:
            last, first = self.seen[-1], self.seen[0]
            dx, dy = last[0] - first[0], last[1] - first[1]
            norm = math.hypot(dx, dy)
            beyond = [(last[0] + self.BEYOND_M * dx / norm, last[1] + self.BEYOND_M * dy / norm)] if norm > 0.2 else []
            self.waypoints = [last] + beyond
        while self.waypoints and math.hypot(*self.waypoints[0]) < self.REACHED_M:
            self.waypoints.pop(0)
        if not self.waypoints:
            return None
        x, y = self.waypoints[0]
        bearing = math.degrees(math.atan2(y, x))  # positive: to the right
        linear = 1.0 if abs(bearing) < 20 else 0.5 if abs(bearing) < 45 else 0.0
        return np.array([linear, np.clip(bearing / (ANGULAR_SCALE_DPS * DT_S), -1.0, 1.0)], dtype=np.float32)

    def moved(self, mask: np.ndarray, action: np.ndarray) -> None:
        """Dead reckoning: the tracker turned, then drove, by ``action`` from ``mask``'s view; move every kept
        point the opposite way."""
        forward = float(np.clip(action[0], -1, 1)) * LINEAR_SCALE_MPS * DT_S
        turn = math.radians(turn_command_deg(action))  # positive: right
        c, s = math.cos(turn), math.sin(turn)
        self._shift(lambda p: (c * p[0] + s * p[1] - forward, -s * p[0] + c * p[1]))
        self._last_mask, self._last_forward = mask, forward
        self._last_turn_deg = turn_command_deg(action)

    def _undo_a_blocked_move(self, mask: np.ndarray) -> None:
        """A forward command that left the view unchanged, or only turned it, was blocked (the tracker turned but
        did not move)."""
        if self._last_mask is None or self._last_forward <= 0:
            self.stuck = 0
            return
        # An empty view (floor and sky) looks the same wherever the tracker is: no evidence either way.
        unchanged = (np.any(mask != self._last_mask, axis=-1).mean() < self.STILL_PIXELS
                     and np.any(mask != 0, axis=-1).mean() >= self.STRUCTURE_PIXELS)
        if unchanged or self._looks_blocked(self._last_mask, mask, self._last_turn_deg):
            forward = self._last_forward
            self._shift(lambda p: (p[0] + forward, p[1]))
            self.stuck += 1
        else:
            self.stuck = 0

    def _shift(self, move) -> None:
        self.seen = [move(p) for p in self.seen]
        self.waypoints = [move(p) for p in self.waypoints]


# Nearer than this the tracker only backs away. A box cut by an occluder or the image's edge is shorter than
# the person, so it can put the target farther than it is, never nearer: the guard misses, it does not misfire.
# (Held-out, 130 / 150 / 170 cm: FlexibleRoom 58 of 60 each, speed 163 / 165 / 165 of 180; docs/agap.md.)
TOO_CLOSE_CM = 150.0


def beyond_every_goal(box) -> bool:
    """Whether the target's box (None: no target pixels) puts it farther than the farthest goal distance."""
    return box is not None and bbox_to_polar(box)[0] > RHO_RANGE_CM[1]


def too_close(box) -> bool:
    """Whether the target's box (None: no target pixels) puts it nearer than ``TOO_CLOSE_CM``."""
    return box is not None and bbox_to_polar(box)[0] < TOO_CLOSE_CM


def keep_in_range(action: np.ndarray, box) -> np.ndarray:
    """``action``, but at full speed forward when the target's box puts it beyond the farthest goal distance,
    and at full speed back when it puts it nearer than ``TOO_CLOSE_CM``; the turn is the policy's."""
    if beyond_every_goal(box):
        return np.array([1.0, action[1]], dtype=np.float32)
    if too_close(box):
        return np.array([-1.0, action[1]], dtype=np.float32)
    return action


class ProgressTest:
    """Did the last 2 s of full-forward driving at a target seen ahead, into an obstacle close ahead, make headway?

    ``record(mask, box, action)`` after each step, ``no_headway(mask)`` before the next. A tracker that drives
    at full speed at a target ahead closes on it unless the target walks faster than the tracker's top
    speed, which the unseen scenes' user never does while more than 2.5 m ahead; if the box's distance
    still grew, the tracker was held. FlexibleRoom's 2.0 m/s target does outrun it: asking for the obstacle
    on every step, not only the last, kept the speed protocol at 168 of 180 held-out episodes, against 162.
    Measured on held-out seeds (docs/agap.md, session 13): in 25 of 28 firings the tracker had covered at
    most 0.9 m of the 2 m commanded.
    """

    WINDOW = 20  # steps (2 s)
    MIN_FORWARD = 0.9  # the commands that count as full forward
    MAX_BEARING_DEG = 25.0  # the target seen this near the heading on every step it was seen ...
    MIN_SEEN = 16  # ... and seen on at least this many of the window's steps
    GROWTH_CM = 50.0  # the box's distance grew by at least this (median of the last 5 against the first 5)
    # An obstacle close ahead: structure in at least half of the bottom four rows of the middle 12 columns of
    # a 64-pixel mask, the policy's input (its bottom row sees the floor 1.02 m ahead), on every step of it.
    NEAR_ROWS, NEAR_COLUMNS, NEAR_SHARE = slice(60, 64), slice(26, 38), 0.5

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self._steps: list[tuple[float, tuple[float, float] | None]] = []  # (forward into an obstacle, box polar)

    def record(self, mask: np.ndarray, box, action: np.ndarray) -> None:
        forward = float(action[0]) if self._obstacle_ahead(mask) else 0.0
        self._steps = (self._steps + [(forward, bbox_to_polar(box) if box is not None else None)])[-self.WINDOW:]

    def no_headway(self, mask: np.ndarray) -> bool:
        if len(self._steps) < self.WINDOW or any(forward < self.MIN_FORWARD for forward, _p in self._steps):
            return False
        seen = [polar for _f, polar in self._steps if polar is not None]
        if len(seen) < self.MIN_SEEN or any(abs(theta) > self.MAX_BEARING_DEG for _rho, theta in seen):
            return False
        growth = np.median([rho for rho, _t in seen[-5:]]) - np.median([rho for rho, _t in seen[:5]])
        return growth >= self.GROWTH_CM and self._obstacle_ahead(mask)

    def _obstacle_ahead(self, mask: np.ndarray) -> bool:
        return IS_STRUCTURE[mask[self.NEAR_ROWS, self.NEAR_COLUMNS, 1]].mean() >= self.NEAR_SHARE


def nearer_free_side(mask: np.ndarray, fallback: float) -> float:
    """-1 (left) or +1: the side on which the structure across the bottom row ends nearer the middle of the
    view; ``fallback`` when both are as near (or neither ends)."""
    row = IS_STRUCTURE[mask[-1, :, 1]]
    half = row.size // 2
    left = next((k for k in range(half) if not row[half - 1 - k]), None)
    right = next((k for k in range(half) if not row[half + k]), None)
    if left == right:
        return fallback
    if left is None or right is None:
        return -1.0 if right is None else 1.0
    return -1.0 if left < right else 1.0


class WallSlide:
    """``reset()`` per episode, then ``action_for(mask, box, side)`` each step and ``moved(mask, action)``."""

    FORWARD = 0.3  # the commands that count: more than this forward
    CONFIRM = 3  # still views in a row before sliding (a move towards distant structure may look still once)
    # A target seen beyond the farthest goal, over a low obstacle that holds the tracker, walks out of range.
    # There the slide waits for this many still views: with 3, one FlexibleRoom episode in 60 was lost.
    FAR_CONFIRM = 6
    SLIDE_STEPS = 15  # 1.5 s: 45° of turn

    def __init__(self, hidden_only: bool = True, blocked_test: BlockedMoveTest | None = None,
                 progress_test: ProgressTest | None = None):
        # slide only while the target is out of the mask or seen beyond the farthest goal (measured: docs/agap.md)
        self.hidden_only = hidden_only
        self._looks_blocked = blocked_test or BlockedMoveTest()
        self.progress_test = progress_test  # None: only still views start the slide
        self.reset()

    def reset(self) -> None:
        self._last_mask, self._last_action, self._box = None, None, None
        self.still_views, self.sliding, self.side = 0, 0, 1.0
        if self.progress_test is not None:
            self.progress_test.reset()

    def action_for(self, mask: np.ndarray, box, side: float) -> np.ndarray | None:
        """The slide's action (``side`` +1 turns right, -1 left), or None. ``box``: the mask's target box."""
        if self._last_action is not None and self._last_action[0] > self.FORWARD:
            blocked = self._looks_blocked(self._last_mask, mask, turn_command_deg(self._last_action))
            self.still_views = self.still_views + 1 if blocked else 0
        else:
            self.still_views = 0
        if self.sliding == 0 and self.still_views >= self.CONFIRM and self._may_slide(box):
            self.sliding, self.side = self.SLIDE_STEPS, side
        if self.sliding == 0 and self.progress_test is not None and self.progress_test.no_headway(mask):
            self.sliding, self.side = self.SLIDE_STEPS, nearer_free_side(mask, side)
            self.progress_test.reset()
        self._box = box
        if self.sliding == 0:
            return None
        self.sliding -= 1
        return np.array([1.0, self.side], dtype=np.float32)

    def moved(self, mask: np.ndarray, action: np.ndarray) -> None:
        """The action taken from ``mask``, the view :meth:`action_for` was last given."""
        self._last_mask, self._last_action = mask, action
        if self.progress_test is not None:
            self.progress_test.record(mask, self._box, action)

    def _may_slide(self, box) -> bool:
        """Whether a blocked tracker may slide now, with the target's box ``box`` (None: out of the mask)."""
        if box is None or not self.hidden_only:
            return True
        return self.still_views >= self.FAR_CONFIRM and beyond_every_goal(box)


class SearchReflexes:
    """``reset()`` per episode, then ``act(mask, policy_action)`` each step: the action the tracker takes."""

    def __init__(self, exit_search: ExitSearch | None = None, hidden_seek: HiddenTargetSeek | None = None,
                 range_guard: bool = True, wall_slide: WallSlide | bool = True, progress_test: bool = False,
                 map_chase: bool = False):
        shared = BlockedMoveTest()  # the seek and the slide ask it the same question each step
        self.exit_search = exit_search or ExitSearch()
        self.hidden_seek = hidden_seek or HiddenTargetSeek(shared)
        self.range_guard = range_guard
        # True: the default slide (with the progress test if asked); False: none
        self.wall_slide = (WallSlide(blocked_test=shared, progress_test=ProgressTest() if progress_test else None)
                           if wall_slide is True else wall_slide or None)
        if map_chase:  # hievt-search-map; imported here, as it pulls in the planner
            from uc_evt_bench.hievt.mapchase import MapChase

            self.map_chase = MapChase()
        else:
            self.map_chase = None

    def reset(self) -> None:
        self.exit_search.reset()
        self.hidden_seek.reset()
        if self.wall_slide is not None:
            self.wall_slide.reset()
        if self.map_chase is not None:
            self.map_chase.reset()

    def act(self, mask: np.ndarray, policy_action: np.ndarray, goal_box=None) -> np.ndarray:
        """``goal_box``: the instruction's goal box, which the map chase's oracle follows (None: not known)."""
        box = target_box(mask)  # once a step, for all of them (~85 µs each time)
        chase = None
        if self.map_chase is not None:
            goal = bbox_to_polar(goal_box) if goal_box is not None else (sum(RHO_RANGE_CM) / 2, 0.0)  # mid-range
            chase = self.map_chase.action_for(mask, box, *goal)
        action = keep_in_range(policy_action, box) if self.range_guard else policy_action
        # Both run every step: each keeps its own record of where the target was.
        turn_to_exit = self.exit_search.action_for(box)
        seek = self.hidden_seek.action_for(mask, box, self.exit_search.exited)
        reflex = turn_to_exit if turn_to_exit is not None else seek
        if self.wall_slide is not None:
            slide = self.wall_slide.action_for(mask, box, self._target_side(box))
            reflex = slide if slide is not None else reflex
        # Going round the block comes first, but not after a target that left through a side: the chase's estimate
        # of it is its last whole box, and it drove on while the target went round the tracker (session 54).
        reflex = chase if chase is not None and turn_to_exit is None else reflex
        action = action if reflex is None else reflex
        self.hidden_seek.moved(mask, action)
        if self.wall_slide is not None:
            self.wall_slide.moved(mask, action)
        if self.map_chase is not None:
            self.map_chase.moved(action)
        return action

    def _target_side(self, box) -> float:
        """+1 (right) or -1: where a hidden target is being sought, else where it was last seen."""
        waypoints = self.hidden_seek.waypoints
        if box is None and waypoints:
            return 1.0 if waypoints[0][1] >= 0 else -1.0
        return self.exit_search.side
