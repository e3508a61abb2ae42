"""``hievt-search-map`` with parts of its belief world replaced by the truth: privileged diagnostics of where its
chase loses what the planned oracle keeps (docs/agap.md, "What the mask map costs", session 32). Each is an agent
for the runner (privileged: reported, never ranked):

    UNSEEN=BrassGardens,ContainerYard,DesertRuins,ModularOldTown,OldFactory,ParkingLot,RoofCity,Suburb,Supermarket
    python -m uc_evt_bench.run --agent scripts/belief_truth.py:TruthSeen --protocol main --scenes $UNSEEN \\
        --episodes 10 --seed 7300000 --workers 2

- ``TruthTarget``: the chase knows where the target stands (its distance and bearing from the true poses); the
  map and the pose stay the masks'.
- ``TruthGrid``: the planner's grid is the scene's true static obstacles, laid into the map's frame by the true
  pose now (so it is right round the tracker whatever dead reckoning has drifted), with the view's vehicles as the
  masks mark them; the target stays the masks'. ``TruthBoth``: both. ``TruthAll``: both, and the planner's grid
  has the scene's ground heights (the belief grid is level). ``TruthPose``: the true pose carried into the map's
  frame instead of dead reckoning, the masks' obstacles; ``TruthEverything``: the true pose, obstacles and target;
  ``TruthEverythingSeen``: and the oracle told whether the env counts the target as seen (within 7.5 m and 45°,
  pixels showing), where the others tell it whether the mask shows target pixels; ``TruthWorld``: and the other
  people and the cars where they stand, laid into the map's frame for its oracle (the belief world has none of
  them but the current view's vehicles, standing).
- ``TruthTargetHidden`` / ``TruthTargetSeen`` (session 35): the true target only while its box is absent (in
  place of the carry) / only while some of its box shows (carried on from there once hidden); dev unseen 55 and
  55 of 90, ``TruthTarget`` 56.
- ``TruthSeen``: the true obstacles only in the cells the masks hold evidence on (a foot or a free sight line not
  yet faded), the rest free as the belief map has them: what a map that read what it saw without error would give.
- ``NoFalse`` / ``NoMissed``: the belief map less its false obstacles / plus the true ones it has evidence on and
  does not block.
- Session 33's, bisecting ``TruthWorld`` against the hand-over (docs/agap.md, "The chase's plumbing"):
  ``TrueOracle``: the env's own ``PlannedOracle`` in the chase's place, acting every step on the env's info,
  driving while the corridor watch says blocked and it goes round (session 30's hand-over);
  ``TrueOracleWhenBlocked``: acting only then; ``TruthWorldEveryStep``: ``TruthWorld``'s oracle acting every step;
  ``TruthWorldSnap``, ``TruthGridSnap``, ``TruthSeenSnap``, ``TruthTargetSnap``: with the snapping planner
  (``SnappingPathPlanner``; dev unseen: World 78, Grid 63, Seen 57, Target 53 of 90); session 34's
  ``TruthEverythingSnap`` (72), ``TruthBothSnap`` (67), ``TruthPoseGridSnap`` (53), ``TruthPoseSnap`` (49).

The dead reckoning (``MaskMap._free_at``) keeps the belief map in every case but the three with the true pose.

Run as a script, it counts how often ``hievt-search-map``'s own map blocks a cell the scene leaves free, among the
cells it holds evidence on, by distance from the tracker (every step of the episodes; the truth laid in as
``TruthGridMap`` does, whose 0.2 m cells are marked wherever an obstacle touches them, so the share is if anything
low), and how the map holds the cells the scene blocks: blocked, believed free on sight lines' evidence, forgotten
(once blocked, no evidence now) or never seen (session 37):

    python scripts/belief_truth.py --scenes ModularOldTown,Supermarket --episodes 3 --seed 7300000
"""

from __future__ import annotations

import argparse
import collections
import math
from types import SimpleNamespace

import numpy as np

from uc_evt_bench.hievt.agent import HIEVTMapSearchAgent
from uc_evt_bench.hievt.corridor import BlockedWalkWatch
from uc_evt_bench.hievt.mapchase import MapChase
from uc_evt_bench.hievt.maskmap import MaskMap, shifted_cells
from uc_evt_bench.hievt.search import SearchReflexes
from uc_evt_bench.planned_oracle import PlannedOracle
from uc_evt_bench.runner.protocols import make_jobs
from uc_evt_bench.runner.replay import EpisodeReplay
from uc_evt_bench.world.navigation import OccupancyGrid, PathPlanner, SnappingPathPlanner

BANDS_M = ((0.0, 1.5), (1.5, 3.0), (3.0, 4.5))  # distance from the tracker [m]


class TruthGridMap(MaskMap):
    """``blocked()``: the scene's true static obstacles in the map's frame (off the scene: blocked), plus the view's
    vehicles; ``world`` is set by the agent's ``attach``."""

    world = None

    def scene_cells(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each map cell's centre as a cell (i, j) of the scene's grid, laid in by the true pose now, and whether it
        is on the scene."""
        centres = (np.arange(self.CELLS) + 0.5) * self.RES
        forward, right = self.to_tracker(*np.meshgrid(centres, centres, indexing="ij"))
        wx, wy = MaskMap.to_map(self.world.tracker, forward, right)  # the true tracker's to_map
        grid = self.world.scene.grid
        i = np.floor((wx - grid.origin_m[0]) / grid.resolution_m).astype(int)
        j = np.floor((wy - grid.origin_m[1]) / grid.resolution_m).astype(int)
        return i, j, (i >= 0) & (i < grid.shape[0]) & (j >= 0) & (j < grid.shape[1])

    @staticmethod
    def laid_in(values: np.ndarray, cells, off_scene) -> np.ndarray:
        """The scene grid's ``values`` at ``cells`` (``scene_cells()``), ``off_scene`` where they fall off it."""
        i, j, inside = cells
        out = np.full(i.shape, off_scene, values.dtype)
        out[inside] = values[i[inside], j[inside]]
        return out

    def true_blocked(self) -> np.ndarray:
        return self.laid_in(self.world.scene.grid.blocked, self.scene_cells(), True)

    def blocked(self) -> np.ndarray:
        return self.true_blocked() | self.cars


class TruthGroundMap(TruthGridMap):
    """``TruthGridMap`` whose planner's grid also has the scene's ground heights (the belief map's is level, so its
    planner takes a step too high to climb for floor)."""

    def grid(self) -> OccupancyGrid:
        scene, cells = self.world.scene.grid, self.scene_cells()
        blocked = self.laid_in(scene.blocked, cells, True) | self.cars
        heights = self.laid_in(scene.height_m, cells, 0.0).astype(np.float32)
        return OccupancyGrid((0.0, 0.0), self.RES, blocked, heights, scene.max_step_m)


class TruePose:
    """Mixin for a ``TruthGridMap``: the tracker's pose is the true one, carried into the map's frame from where the
    episode started, in place of dead reckoning."""

    def __init__(self):
        super().__init__()
        self.on_shift.append(self._shift_start)

    def reset(self) -> None:
        super().reset()
        self._start = None  # the true pose and the map's at the first view

    def _shift_start(self, dx: float, dy: float) -> None:
        (true, (x, y, yaw)) = self._start
        self._start = (true, (x - dx, y - dy, yaw))

    def observe(self, mask: np.ndarray) -> None:
        t = self.world.tracker
        if self._start is None:
            self._start = (SimpleNamespace(x=t.x, y=t.y, yaw=t.yaw), (self.x, self.y, self.yaw))
        true, (x, y, yaw) = self._start
        self.x, self.y = MaskMap.to_map(SimpleNamespace(x=x, y=y, yaw=yaw), *MaskMap.to_tracker(true, t.x, t.y))
        self.yaw = (yaw + t.yaw - true.yaw + math.pi) % (2 * math.pi) - math.pi
        self._recentre()
        super().observe(mask)

    def moved(self, action: np.ndarray) -> None:
        """No dead reckoning: the next view reads the pose."""


class TruthPoseMap(TruePose, TruthGridMap):
    """The belief map's obstacles, the true pose."""

    def blocked(self) -> np.ndarray:
        return MaskMap.blocked(self)


class TruthPoseGridMap(TruePose, TruthGridMap):
    """The true obstacles and the true pose."""


class TruthSeenMap(TruthGridMap):
    def blocked(self) -> np.ndarray:
        return (self.true_blocked() & (self.score != 0)) | self.cars


class NoFalseMap(TruthGridMap):
    def blocked(self) -> np.ndarray:
        return MaskMap.blocked(self) & (self.true_blocked() | self.cars)


class NoMissedMap(TruthGridMap):
    def blocked(self) -> np.ndarray:
        return MaskMap.blocked(self) | (self.true_blocked() & (self.score != 0))


class TruthChase(MapChase):
    """The chase over ``mask_map``; with ``truth_target`` the target's position is the true one every step."""

    def __init__(self, mask_map: MaskMap | None = None, truth_target: bool = False, truth_visible: bool = False,
                 truth_others: bool = False, planner: type[PathPlanner] = PathPlanner):
        self.world, self.truth_target, self.true_info = None, truth_target, None
        super().__init__(mask_map, planner)
        if truth_visible or truth_others:
            belief_act = self.oracle.act

            def act(obs, info):
                if truth_visible:  # whether the env counts the target as seen, not whether pixels show it
                    info = {**info, "target_visible": bool(self.true_info["target_visible"])}
                if truth_others:
                    self._lay_in_others()
                return belief_act(obs, info)
            self.oracle.act = act

    def _lay_in_others(self) -> None:
        """The other people and the cars where they truly stand now, in the map's frame, for the oracle (needs a
        ``TruthGridMap``)."""
        world, belief = self.world, self.oracle.world
        laid_in = (self.map.to_map(*MaskMap.to_tracker(world.tracker, q.walker.x, q.walker.y))
                   for q in world.people[1:])
        belief.people = [None] + [SimpleNamespace(walker=SimpleNamespace(x=x, y=y)) for x, y in laid_in]
        traffic = world.scene.traffic
        belief.scene.traffic = None if traffic is None else SimpleNamespace(
            footprint=lambda pad_m: self.map.laid_in(traffic.footprint(pad_m), self.map.scene_cells(), False))

    def bind(self, world) -> None:
        self.world = world
        if isinstance(self.map, TruthGridMap):
            self.map.world = world

    def _cut(self, box) -> bool:
        # knowing the target, no box is read: the oracle's distance and bearing come from target_xy
        return True if self.truth_target else super()._cut(box)

    def _record(self) -> None:
        self._truth() if self.truth_target else super()._record()

    def _carry_on(self) -> None:
        if not self.truth_target:
            return super()._carry_on()
        self.hidden_steps += 1
        self._truth()

    def _truth(self) -> None:
        walker = self.world.target.walker
        forward, right = MaskMap.to_tracker(self.world.tracker, walker.x, walker.y)  # the true tracker's to_tracker
        self.target_xy = self._clamped(self.map.to_map(forward, right))
        self.seen.append((self.step, self.target_xy))


class HiddenTruthChase(TruthChase):
    """The masks' target while its box shows; the true one while it does not, in place of the carry (session 35)."""

    _cut, _record = MapChase._cut, MapChase._record  # the box read as the masks' chase reads it

    def __init__(self):
        super().__init__(truth_target=True)


class SeenTruthChase(TruthChase):
    """The true target while any of its box shows (cut or whole), carried on from there as the masks' is once
    hidden (session 35)."""

    _carry_on = MapChase._carry_on

    def __init__(self):
        super().__init__(truth_target=True)


class EveryStepChase(TruthChase):
    """``TruthChase`` whose oracle acts on every step once the target has been seen, as the privileged hand-over's
    does (its path, stall watch and PID carried through the clear steps), its action taken only while blocked."""

    def _walk_clear(self, mask, box, goal_rho_cm, goal_theta_deg) -> None:
        self._oracle_action(mask, box, goal_rho_cm, goal_theta_deg)  # for the oracle's state; the action is unused


class TrueOracleChase:
    """Session 30's privileged hand-over in the chase's place: the env's own ``PlannedOracle`` (the scene's grid, the
    true world) acts on every step on the env's info and drives while the corridor watch says blocked and it goes
    round."""

    def __init__(self):
        self.watch, self.oracle, self.true_info = BlockedWalkWatch(), None, None

    def reset(self) -> None:
        self.watch.reset()

    def bind(self, world) -> None:  # after the env's reset: the oracle reads the new layout
        self.oracle = PlannedOracle(SimpleNamespace(unwrapped=SimpleNamespace(world=world)))
        self.oracle.reset()

    def action_for(self, mask, box, goal_rho_cm, goal_theta_deg):
        action = self.oracle.act({"mask": mask}, self.true_info)
        blocked = self.watch.update(mask, box)
        return action if blocked and self.oracle.chasing else None

    def moved(self, action) -> None:
        pass


class TrueOracleWhenBlockedChase(TrueOracleChase):
    """``TrueOracleChase`` whose oracle acts only while the watch says blocked, as the belief chase's does: on a clear
    step it keeps the target's footsteps and forgets its chase (path, stall watch, PID)."""

    def action_for(self, mask, box, goal_rho_cm, goal_theta_deg):
        oracle = self.oracle
        if not self.watch.update(mask, box):
            oracle.keep_only_the_footsteps((oracle.world.target.walker.x, oracle.world.target.walker.y))
            return None
        action = oracle.act({"mask": mask}, self.true_info)
        return action if oracle.chasing else None


def _privileged(make_chase):
    class Diagnostic(HIEVTMapSearchAgent):
        privileged = True

        def __init__(self, **kwargs):
            reflexes = SearchReflexes(progress_test=True)  # its own chase is not built, only to be replaced
            reflexes.map_chase = self.chase = make_chase()
            kwargs.setdefault("reflexes", reflexes)
            super().__init__(**kwargs)

        def attach(self, env) -> None:
            self.chase.bind(env.unwrapped.world)

        def act(self, observation, info=None):
            self.chase.true_info = info
            return super().act(observation)
    return Diagnostic


TruthTarget = _privileged(lambda: TruthChase(truth_target=True))
TruthGrid = _privileged(lambda: TruthChase(TruthGridMap()))
TruthBoth = _privileged(lambda: TruthChase(TruthGridMap(), truth_target=True))
TruthSeen = _privileged(lambda: TruthChase(TruthSeenMap()))
TruthAll = _privileged(lambda: TruthChase(TruthGroundMap(), truth_target=True))
TruthPose = _privileged(lambda: TruthChase(TruthPoseMap()))
TruthEverything = _privileged(lambda: TruthChase(TruthPoseGridMap(), truth_target=True))
TruthEverythingSeen = _privileged(lambda: TruthChase(TruthPoseGridMap(), truth_target=True, truth_visible=True))
TruthWorld = _privileged(lambda: TruthChase(TruthPoseGridMap(), truth_target=True, truth_visible=True,
                                            truth_others=True))
TruthWorldEveryStep = _privileged(lambda: EveryStepChase(TruthPoseGridMap(), truth_target=True, truth_visible=True,
                                                         truth_others=True))
TruthWorldSnap = _privileged(lambda: TruthChase(TruthPoseGridMap(), truth_target=True, truth_visible=True,
                                                truth_others=True, planner=SnappingPathPlanner))
TruthGridSnap = _privileged(lambda: TruthChase(TruthGridMap(), planner=SnappingPathPlanner))
TruthSeenSnap = _privileged(lambda: TruthChase(TruthSeenMap(), planner=SnappingPathPlanner))
TruthTargetSnap = _privileged(lambda: TruthChase(truth_target=True, planner=SnappingPathPlanner))
TruthEverythingSnap = _privileged(lambda: TruthChase(TruthPoseGridMap(), truth_target=True,
                                                     planner=SnappingPathPlanner))
TruthPoseGridSnap = _privileged(lambda: TruthChase(TruthPoseGridMap(), planner=SnappingPathPlanner))
TruthPoseSnap = _privileged(lambda: TruthChase(TruthPoseMap(), planner=SnappingPathPlanner))
TruthBothSnap = _privileged(lambda: TruthChase(TruthGridMap(), truth_target=True, planner=SnappingPathPlanner))
TruthTargetHidden = _privileged(HiddenTruthChase)
TruthTargetSeen = _privileged(SeenTruthChase)
TrueOracle = _privileged(TrueOracleChase)
TrueOracleWhenBlocked = _privileged(TrueOracleWhenBlockedChase)
NoFalse = _privileged(lambda: TruthChase(NoFalseMap()))
NoMissed = _privileged(lambda: TruthChase(NoMissedMap()))


MAP_COUNTS = ("blocked", "false", "true", "hit", "believed_free", "forgotten", "never")


def map_against_truth(scenes: str, episodes: int, seed: int,
                      env_kwargs: tuple = ()) -> dict[tuple[str, tuple], dict[str, int]]:
    """(scene, band) -> cell counts summed over every step of ``hievt-search-map`` on the protocol's episodes
    (``env_kwargs``: the env's, as (name, value) pairs): the cells its map blocks (``blocked``) and those of them
    the scene leaves free (``false``); the cells the scene blocks (``true``: its 0.2 m cells an obstacle touches,
    so an obstacle's inside counts too) and how the map holds them: blocked (``hit``), free on the evidence of sight
    lines (``believed_free``), without evidence though once blocked (``forgotten``) or never (``never``)."""
    counts = collections.defaultdict(lambda: dict.fromkeys(MAP_COUNTS, 0))
    agent = HIEVTMapSearchAgent()
    for job in make_jobs("main", scenes, episodes, seed, env_kwargs):
        replay = EpisodeReplay(agent, job)
        truth = TruthGridMap()
        truth.world = replay.env.unwrapped.world
        scene = job.condition.env_id.split("-")[1]
        m = agent.reflexes.map_chase.map
        ever = {"blocked": np.zeros(m.score.shape, bool)}  # cells the map has blocked at some step

        def follow(dx: float, dy: float, ever=ever, m=m) -> None:
            ever["blocked"] = shifted_cells(ever["blocked"], int(round(dx / m.RES)), int(round(dy / m.RES)))

        m.on_shift.append(follow)
        centres = (np.arange(m.CELLS) + 0.5) * m.RES
        for _obs, _info, action in replay:
            if action is None:
                break
            # the map as it stood when the agent chose this action
            truth.x, truth.y, truth.yaw = m.x, m.y, m.yaw
            blocked, true = m.score > 0, truth.true_blocked()
            ever["blocked"] |= blocked
            distance = np.hypot(centres[:, None] - m.x, centres[None, :] - m.y)
            for band in BANDS_M:
                c, inside = counts[scene, band], (distance >= band[0]) & (distance < band[1])
                b, t = blocked & inside, true & inside
                unknown = t & (m.score == 0)
                c["blocked"] += int(b.sum())
                c["false"] += int((b & ~true).sum())
                c["true"] += int(t.sum())
                c["hit"] += int((t & blocked).sum())
                c["believed_free"] += int((t & (m.score < 0)).sum())
                c["forgotten"] += int((unknown & ever["blocked"]).sum())
                c["never"] += int((unknown & ~ever["blocked"]).sum())
        m.on_shift.remove(follow)
        replay.close()
    return dict(counts)


def false_obstacles(scenes: str, episodes: int, seed: int,
                    env_kwargs: tuple = ()) -> dict[tuple[str, tuple], list[int]]:
    """(scene, band) -> [cells blocked that the scene leaves free, cells blocked] (``map_against_truth``)."""
    return {key: [c["false"], c["blocked"]] for key, c in map_against_truth(scenes, episodes, seed, env_kwargs).items()}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenes", required=True, help="comma-separated scene names")
    p.add_argument("--episodes", type=int, default=3, help="episodes per scene")
    p.add_argument("--seed", type=int, default=7300000)
    a = p.parse_args(argv)
    counts = map_against_truth(a.scenes, a.episodes, a.seed)
    print("scene            band      free in the scene / blocked on the map | the scene's blocked cells on the map: "
          "blocked / believed free / forgotten / never seen")
    for (scene, (near, far)), c in sorted(counts.items()):
        true = max(1, c["true"])
        print(f"{scene:16s} {near:.1f}-{far:.1f} m {c['false'] / max(1, c['blocked']):.2f} ({c['false']} of "
              f"{c['blocked']}) | " + " / ".join(f"{c[k] / true:.2f}" for k in MAP_COUNTS[3:]) + f" of {c['true']}")


if __name__ == "__main__":
    main()
