"""Session 31's variants of ``hievt-search-map``'s chase, tried against its FlexibleRoom cost and not shipped
(docs/agap.md, "FlexibleRoom's cost of the map chase"). Each is an agent for the runner:

    python -m uc_evt_bench.run --agent scripts/chase_variants.py:BearingKeep --scenes FlexibleRoom \\
        --episodes 40 --seed 7600000

- ``BearingKeep`` (K) / ``BearingKeep20``: while the target's box is in view, the chase's turn may not take its
  bearing past 30° (20°) off the centre, or past where it already is.
- ``HiddenOnly`` (H): the chase drives only while the box is absent or cut by the image's edge.
- ``FarOnlyWhileSeen`` (D): a target seen whole nearer than 4 m is left to the policy and the other reflexes.
- ``CloseExit`` (E): a target that left by a side with its last uncut box within 3 m is the exit search's.
- ``Walked`` (T) / ``BearingKeepWalked``: cells within 0.5 m of where the target was seen standing are free.
- ``Near`` (N): an obstacle or wall in the mask's bottom row blocks the cells 0.75-0.95 m ahead in those columns
  for the current view.
- ``SmallDetour`` (session 35): while the target's box is whole, a way round that keeps within 1.0 m of the
  straight line to it (a small obstacle the base slides past, as FlexibleRoom's furniture) is left to the policy.
- ``Ground`` (session 35): each view read as if the floor lay as far below the camera as the ground the target
  stands on (``TargetGround``, from its box); within 0.25 m of the level 1.0 m, the shipped reading.
- ``TallBlock`` (session 36): the corridor watch counts only structure taller than the 1.0 m camera
  (``tall_structure_on_walk``: its run up the mask's column passes the horizon), which can hide the whole target;
  FlexibleRoom's furniture (at most 0.9 m) hides legs, not heads, and is left to the policy.
- ``SlowFade`` / ``NoFade`` (session 37): the map forgets a count every 3 s instead of every second, or never
  (sight lines still clear what they cross).
- ``CarDepth`` / ``CarsMapped`` (session 37): vehicles read at a body 0.15 m above the ground (parked cars'), not
  on the floor; and their faces kept in the map as still obstacles' feet.

The rules, each written before the runs it judged: held-out only for a candidate with dev FlexibleRoom
(``--seed 7600000``, 40) >= 36 and dev unseen (``--episodes 10 --seed 7300000``) >= 51 of 90, K (the most
FlexibleRoom among those with dev unseen >= 51) being the first rule's fallback; ship one only with held-out
``main`` FlexibleRoom >= 17 of 20, pooled held-out unseen >= 204 of 360 and a pooled sign test against
``hievt-search-progress`` p < 0.05. K reached held-out and failed the first: 12 of 20. ``Ground``'s (session 35):
held-out only with dev unseen >= 55 of 90; it kept 51, as the shipped chase, and 40 of 90 on the second dev set
(``--seed 7800000``), as the shipped chase (docs/agap.md, "The map read at the target's ground").
``SmallDetour``'s: held-out only with both dev sets' FlexibleRoom >= 66 of 80 and unseen >= 89 of 180; it kept 68
and 84 (docs/agap.md, "A small way round left to the policy"). ``TallBlock``'s (session 36): held-out only with both
dev sets' FlexibleRoom >= 72 of 80 and unseen >= 89 of 180; it kept 68 and 86. ``SlowFade``'s and ``NoFade``'s
(session 37): the second dev sets only with dev unseen >= 56 of 90 and FlexibleRoom >= 31 of 40; they kept 51 and
32, 50 and 30. ``CarDepth``'s and ``CarsMapped``'s: held-out only with >= 33 of the 40 dev episodes of ParkingLot and
Suburb (both dev sets; the shipped chase 29); they kept 28 and 28. These three: docs/agap.md, "The chase variants side
by side".
"""

from __future__ import annotations

import math
import statistics
from collections import deque

import numpy as np

from uc_evt_bench.geometry import CAMERA_HEIGHT_M, FOCAL, PERSON_HEIGHT_M, bbox_to_polar
from uc_evt_bench.hievt.agent import HIEVTMapSearchAgent
from uc_evt_bench.hievt.blocked import IS_STRUCTURE
from uc_evt_bench.hievt.corridor import BlockedWalkWatch, corridor_spans
from uc_evt_bench.hievt.mapchase import MapChase
from uc_evt_bench.hievt.maskmap import IS_HIDING, IS_STILL, IS_VEHICLE, MaskMap, lowest_row, shifted_cells
from uc_evt_bench.hievt.search import SearchReflexes, turn_command_deg
from uc_evt_bench.planned_oracle import segment_distance
from uc_evt_bench.world.navigation import SnappingPathPlanner


class BearingKeepChase(MapChase):
    LIMIT_DEG = 30.0

    def action_for(self, mask, box, goal_rho_cm, goal_theta_deg):
        action = super().action_for(mask, box, goal_rho_cm, goal_theta_deg)
        if action is None or box is None:
            return action
        theta, turn = bbox_to_polar(box)[1], turn_command_deg(action)  # both positive right
        after, bound = theta - turn, max(self.LIMIT_DEG, abs(theta))
        if abs(after) > bound:
            action = np.array(action, dtype=np.float32)
            action[1] = (theta - math.copysign(bound, after)) / turn * action[1]
        return action


class BearingKeep20Chase(BearingKeepChase):
    LIMIT_DEG = 20.0


class HiddenOnlyChase(MapChase):
    def action_for(self, mask, box, goal_rho_cm, goal_theta_deg):
        action = super().action_for(mask, box, goal_rho_cm, goal_theta_deg)
        return action if self.box_polar is None else None


class FarOnlyWhileSeenChase(MapChase):
    NEAR_M = 4.0

    def action_for(self, mask, box, goal_rho_cm, goal_theta_deg):
        action = super().action_for(mask, box, goal_rho_cm, goal_theta_deg)
        if action is None or self.box_polar is None:
            return action
        return None if self.box_polar[0] / 100 < self.NEAR_M else action


class CloseExitChase(MapChase):
    """The exit search turns for a hidden target exactly when it saw it leave by a side (``exited``)."""
    CLOSE_M = 3.0

    def __init__(self, exit_search):
        self.exit_search = exit_search
        super().__init__()

    def action_for(self, mask, box, goal_rho_cm, goal_theta_deg):
        action = super().action_for(mask, box, goal_rho_cm, goal_theta_deg)
        close = self.last_rho_m is not None and self.last_rho_m < self.CLOSE_M
        return None if box is None and self.exit_search.exited and close else action


class WalkedMaskMap(MaskMap):
    WALKED_M = 0.5

    def reset(self):
        super().reset()
        self.walked = np.zeros((self.CELLS, self.CELLS), bool)
        n = int(math.ceil(self.WALKED_M / self.RES))
        di, dj = np.mgrid[-n:n + 1, -n:n + 1]
        inside = (di * self.RES) ** 2 + (dj * self.RES) ** 2 <= self.WALKED_M ** 2
        self._disk = di[inside], dj[inside]

    def stood(self, x, y):
        i, j = int(x / self.RES) + self._disk[0], int(y / self.RES) + self._disk[1]
        on = (i >= 0) & (i < self.CELLS) & (j >= 0) & (j < self.CELLS)
        self.walked[i[on], j[on]] = True

    def blocked(self):
        return super().blocked() & ~self.walked

    def _blocked_window(self, i, j, k):
        return super()._blocked_window(i, j, k) & ~self.walked[i - k:i + k + 1, j - k:j + k + 1]

    def _recentre(self):
        before = self.x, self.y
        super()._recentre()
        di, dj = (int(round((b - a) / self.RES)) for b, a in zip(before, (self.x, self.y)))
        if di or dj:
            self.walked = shifted_cells(self.walked, di, dj)


class NearMaskMap(MaskMap):
    NEAR_M = (0.75, 0.85, 0.95)

    def observe(self, mask):
        super().observe(mask)
        cols = np.nonzero(IS_STILL[mask[mask.shape[0] - 1, :, 1]])[0]
        if len(cols):
            along = np.repeat(np.array(self.NEAR_M)[None, :], len(cols), 0)
            self.cars.reshape(-1)[self._cells(along, along * self._rays[2][cols][:, None])] = True


class _OwnMap(MapChase):
    """The chase over a map of another class (``MAP``)."""
    MAP = MaskMap

    def __init__(self):
        super().__init__(self.MAP())


class WalkedChase(_OwnMap):
    MAP = WalkedMaskMap

    def _record(self):
        before = self.seen[-1] if self.seen else None
        super()._record()
        if self.seen and self.seen[-1] is not before:
            self.map.stood(*self.target_xy)


class BearingKeepWalkedChase(BearingKeepChase, WalkedChase):
    pass


class NearChase(_OwnMap):
    MAP = NearMaskMap


def _agent(make_chase):
    class Variant(HIEVTMapSearchAgent):
        def __init__(self, **kwargs):
            reflexes = SearchReflexes(progress_test=True)  # its own chase is not built, only to be replaced
            reflexes.map_chase = make_chase(reflexes)
            kwargs.setdefault("reflexes", reflexes)
            super().__init__(**kwargs)
    return Variant


BearingKeep = _agent(lambda r: BearingKeepChase())
BearingKeep20 = _agent(lambda r: BearingKeep20Chase())
HiddenOnly = _agent(lambda r: HiddenOnlyChase())
FarOnlyWhileSeen = _agent(lambda r: FarOnlyWhileSeenChase())
CloseExit = _agent(lambda r: CloseExitChase(r.exit_search))
Walked = _agent(lambda r: WalkedChase())
BearingKeepWalked = _agent(lambda r: BearingKeepWalkedChase())
Near = _agent(lambda r: NearChase())
Snap = _agent(lambda r: MapChase(planner=SnappingPathPlanner))  # session 33


class BandSnappingPathPlanner(SnappingPathPlanner):
    """Snaps an end standing in the clearance band only, not one the map blocks outright (a false obstacle under
    the tracker, which the plain planner's fallback, the PID straight at the target, may handle better)."""

    def free_end(self, cell: tuple[int, int]) -> tuple[int, int]:
        i, j = cell
        return cell if self.grid.inside(i, j) and self.grid.blocked[i, j] else super().free_end(cell)


SnapBand = _agent(lambda r: MapChase(planner=BandSnappingPathPlanner))


class NoPhantomChase(MapChase):
    """A hidden target believed within ``PHANTOM_M`` and inside the view is not there (the camera would show it): the
    chase leaves that step to the policy and the other reflexes, where its oracle would stand still not to step
    into it (session 33)."""

    PHANTOM_M = 1.5
    VIEW_HALF_DEG = 45.0

    def action_for(self, mask, box, goal_rho_cm, goal_theta_deg):
        action = super().action_for(mask, box, goal_rho_cm, goal_theta_deg)
        if action is None or box is not None:
            return action
        forward, right = self.map.to_tracker(*self.target_xy)
        in_view = abs(math.degrees(math.atan2(right, forward))) < self.VIEW_HALF_DEG
        return None if in_view and math.hypot(forward, right) < self.PHANTOM_M else action


SnapNoPhantom = _agent(lambda r: NoPhantomChase(planner=SnappingPathPlanner))


class SmallDetourChase(MapChase):
    """While the target's box is whole and the oracle is not backing out, a way round whose every waypoint lies
    within ``SMALL_DETOUR_M`` of the straight line to the target is the policy's: the oracle's path and stall watch
    are dropped for the step."""

    SMALL_DETOUR_M = 1.0

    def action_for(self, mask, box, goal_rho_cm, goal_theta_deg):
        action = super().action_for(mask, box, goal_rho_cm, goal_theta_deg)
        oracle = self.oracle
        if action is None or self.box_polar is None or oracle.backing or not oracle.path:
            return action
        here = (self.map.x, self.map.y)
        if max(segment_distance(p, here, self.target_xy) for p in oracle.path) >= self.SMALL_DETOUR_M:
            return action
        oracle.path, oracle.last_xy, oracle.chasing = [], None, False
        return None


SmallDetour = _agent(lambda r: SmallDetourChase())


class TargetGround:
    """How far the camera stands above the ground the target walks on, from its box (session 35).

    A whole box's height gives the target's distance (taking it as 1.75 m tall; people are 1.62-1.85 m), and at
    that distance its bottom row lies the camera's height above the target's ground below the horizon, so that
    height is ``1.75 m · (bottom - 0.5) / box height``. A reading is taken only from a box whose feet show (the
    row just below it, across its columns, is floor: legs hidden by a low obstacle read the target higher) and
    that puts the target within 6 m (farther, a pixel moves it by decimetres); the median of the last 10. Within
    0.25 m of the level 1.0 m (the step a base climbs) it says 1.0 m, so level scenes read as before.
    """

    READINGS, MAX_DEPTH_M, LEVEL_WITHIN_M = 10, 6.0, 0.25
    LOWEST_M, HIGHEST_M = 0.3, 4.0

    def __init__(self):
        self.readings = deque(maxlen=self.READINGS)

    def reset(self) -> None:
        self.readings.clear()

    def update(self, mask: np.ndarray, whole_box) -> float:
        """The camera's height above the target's ground [m], after this view's box (None: no whole box)."""
        if whole_box is not None and self._feet_show(mask, whole_box):
            _cx, cy, _w, h = whole_box
            self.readings.append(PERSON_HEIGHT_M * (cy + h / 2 - 0.5) / h)
        if not self.readings:
            return CAMERA_HEIGHT_M
        height = min(max(statistics.median(self.readings), self.LOWEST_M), self.HIGHEST_M)
        return height if abs(height - CAMERA_HEIGHT_M) > self.LEVEL_WITHIN_M else CAMERA_HEIGHT_M

    def _feet_show(self, mask: np.ndarray, box) -> bool:
        size = mask.shape[0]
        cx, cy, w, h = box
        below = int(round((cy + h / 2) * size))
        left, right = int(round((cx - w / 2) * size)), int(round((cx + w / 2) * size))
        return below < size and not mask[below, left:right].any() and FOCAL * PERSON_HEIGHT_M / h <= self.MAX_DEPTH_M


class GroundChase(MapChase):
    """The chase whose map reads each view at the target's ground."""

    def __init__(self):
        self.ground = TargetGround()  # before MapChase.__init__, which resets
        super().__init__()

    def reset(self) -> None:
        super().reset()
        self.ground.reset()

    def action_for(self, mask, box, goal_rho_cm, goal_theta_deg):
        self.map.camera_height_m = self.ground.update(mask, None if box is None or self._cut(box) else box)
        return super().action_for(mask, box, goal_rho_cm, goal_theta_deg)


Ground = _agent(lambda r: GroundChase())


def tall_structure_on_walk(mask: np.ndarray, box) -> bool:
    """Whether structure on the straight walk to the target seen in ``box`` rises above the horizon: some structure
    pixel of the corridor heads an unbroken run of its own category up its column past the horizon row, so the thing
    is taller than the 1.0 m camera and can hide the whole target. FlexibleRoom's furniture (at most 0.9 m) never
    does: over it the tracker sees the target's head."""
    code, size = mask[..., 1], mask.shape[0]
    above = int(np.ceil(size / 2 - 0.5))  # rows whose centre lies above the horizon: 0 .. above-1
    for r, a, b in corridor_spans(size, box):
        for c in np.flatnonzero(IS_STRUCTURE[code[r, a:b]]) + a:
            column = code[:r + 1, c]
            breaks = np.flatnonzero(column != column[r])  # the run from row r up ends below the last break
            if (breaks[-1] + 1 if breaks.size else 0) < above:
                return True
    return False


class TallBlockWatch(BlockedWalkWatch):
    """The corridor watch that counts only structure taller than the camera (``tall_structure_on_walk``)."""

    def view_blocked(self, mask, box) -> bool:
        return tall_structure_on_walk(mask, box)


class TallBlockChase(MapChase):
    """The chase that goes round only what could hide the whole target; over lower things the policy and the
    other reflexes keep a target they see."""

    def __init__(self):
        super().__init__()
        self.watch = TallBlockWatch()


TallBlock = _agent(lambda r: TallBlockChase())  # session 36


class SlowFadeMap(MaskMap):
    """A map that forgets three times as slowly: one count every 3 s instead of every second."""

    FADE_EVERY = 30


class NoFadeMap(MaskMap):
    """A map that never forgets: only sight lines clear a cell."""

    FADE_EVERY = 10 ** 9


SlowFade = _agent(lambda r: MapChase(SlowFadeMap()))  # session 37
NoFade = _agent(lambda r: MapChase(NoFadeMap()))


class CarDepthMap(MaskMap):
    """Vehicles read where their body's bottom edge is, 0.15 m up (parked cars' bodies stand 0.10-0.18 m above the
    ground), not on the floor: their block for the current view at 0.85 of the level-floor depth, and the floor
    seen under a car's front left uncleared."""

    CAR_BOTTOM_M = 0.15
    MAP_CARS = False  # CarsMapped: each vehicle face also adds a foot's evidence to the map, as a still obstacle

    def observe(self, mask: np.ndarray) -> None:
        super().observe(mask)  # the level reading, whose _mark_vehicles below reads the body's height
        size = mask.shape[0]
        _, depth, slope = self._rays
        codes = mask[size // 2:, :, 1]
        still = lowest_row(IS_STILL[codes], size)
        vehicle = lowest_row(IS_VEHICLE[codes], size)
        hiding = lowest_row(IS_HIDING[codes] | np.all(mask[size // 2:] == 255, axis=-1), size)
        faces = np.nonzero((vehicle >= 0) & (vehicle == hiding) & (vehicle > still) & (vehicle < size - 1))[0]
        level = np.minimum(depth[vehicle[faces]], self.MAX_RANGE_M)
        body = level * self._body_scale()
        # the level reading cleared the floor out to `level` at these sight-line points: give back those beyond the body
        nearest = depth[size - 1]
        steps = nearest + np.arange(int(math.ceil((self.MAX_RANGE_M - nearest) / (self.RES / 2)))) * (self.RES / 2)
        under = (steps[None, :] >= body[:, None]) & (steps[None, :] < level[:, None])
        along = np.broadcast_to(steps[None, :], under.shape)[under]
        self._add(along, along * slope[np.repeat(faces, under.sum(axis=1))], self.SIGHT)
        if self.MAP_CARS:
            close = faces[body <= self.MAX_RANGE_M]
            ahead = depth[vehicle[close]] * self._body_scale() + self.RES / 2
            self._add(ahead, ahead * slope[close], self.FOOT)

    def _body_scale(self) -> float:
        return 1.0 - self.CAR_BOTTOM_M / CAMERA_HEIGHT_M

    def _mark_vehicles(self, row, depth, slope, size) -> None:
        super()._mark_vehicles(row, depth * self._body_scale(), slope, size)


class CarsMappedMap(CarDepthMap):
    MAP_CARS = True


CarDepth = _agent(lambda r: MapChase(CarDepthMap()))  # session 37
CarsMapped = _agent(lambda r: MapChase(CarsMappedMap()))
