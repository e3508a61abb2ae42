"""What-if runs of the feasibility oracle with the tracker's or the target's limits changed in this process only.

The benchmark's constants are the paper's: top speed 1 m/s (``LINEAR_SCALE_MPS``), turn rate 30°/s
(``ANGULAR_SCALE_DPS``), and the target's speed segments at ×0.8–1.2 of its nominal speed
(``WalkStyle.speed_factor``). This script patches them before any env is made, runs
``scene_table.PlannedOracle`` on seeds 1000, 1001, … and prints one line per scene, so one can see which
limit makes a scene infeasible. The oracle's PID keeps its normalised output, so with ``--top-speed`` its
speed in m/s scales by the same factor. Nothing here changes the registered envs.

``--target-waits AFTER`` makes the target of every scene a user who waits for their follower: once it has been out
of the tracker's sight for AFTER seconds it stands still until seen again (the scene field ``target_waits_s``;
``--target-walks-on`` clears it). ``--target-lead M`` makes it walk no faster than its nominal speed while farther
than M metres from the tracker (the scene field ``target_lead_m``; 0 clears it). ``--give-way S`` makes people whose
way the tracker blocks wait S seconds, then take a way leading away from it (``people_give_way_s``; 0 clears it).
``--people-clearance M`` makes people (the target too) plan over the cells where a disc of M metres fits (the scene
field ``people_clearance_m``; 0.3: only where the tracker fits). Two changes of the oracle, not the world:
``--follow-within CM`` sets its cap on the distance goal rho* (0: none; the oracle's is 250), and ``--backs-up``
makes it back up 0.5 m after five steps of a forward command that did not move it (the oracle itself backs out
only once stuck twice within 2 s).

Usage: python scripts/feasibility_whatif.py [--top-speed 1.5] [--turn-rate 30] [--target-factor 0.8 1.2]
       [--target-speed 1.0] [--target-waits 1 | --target-walks-on] [--target-lead 2.5] [--give-way 1]
       [--people-clearance 0.3] [--follow-within 250] [--backs-up]
       [--episodes 20] --env UCEVT-Supermarket-v0 ...
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top-speed", type=float, default=1.0, help="tracker speed at action[0] = 1 [m/s]")
    ap.add_argument("--turn-rate", type=float, default=30.0, help="tracker turn rate at action[1] = 1 [deg/s]")
    ap.add_argument("--target-factor", type=float, nargs=2, default=(0.8, 1.2), metavar=("LOW", "HIGH"),
                    help="range of the target's speed segments, as factors on its nominal speed")
    ap.add_argument("--target-speed", type=float, default=1.0, help="the target's nominal speed [m/s]")
    ap.add_argument("--target-waits", type=float, default=None, metavar="AFTER_S",
                    help="the target stands still once hidden this long, until seen again")
    ap.add_argument("--target-walks-on", action="store_true", help="no scene's target waits")
    ap.add_argument("--target-lead", type=float, default=None, metavar="M",
                    help="the target walks no faster than its nominal speed while farther than this from the tracker "
                         "(0: no limit)")
    ap.add_argument("--give-way", type=float, default=None, metavar="S",
                    help="people the tracker blocks wait this long, then take a way leading away (0: 2 s, any way)")
    ap.add_argument("--people-clearance", type=float, default=None, metavar="M",
                    help="people plan over the cells where a disc of this radius fits [m]")
    ap.add_argument("--follow-within", type=float, default=None, metavar="CM", help="cap the oracle's rho* [cm]")
    ap.add_argument("--backs-up", action="store_true", help="the oracle backs up when a forward command is stuck")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--env", nargs="+", required=True)
    args = ap.parse_args()

    import uc_evt_bench.envs.tracking_env as tracking_env
    import uc_evt_bench.world.walker as walker

    tracking_env.LINEAR_SCALE_MPS, tracking_env.ANGULAR_SCALE_DPS = args.top_speed, args.turn_rate
    names = list(walker.WalkStyle.__dataclass_fields__)
    defaults = list(walker.WalkStyle.__init__.__defaults__)
    defaults[names.index("speed_factor")] = tuple(args.target_factor)
    walker.WalkStyle.__init__.__defaults__ = tuple(defaults)  # every Walker's default style

    scene_fields = {}
    if args.target_waits is not None or args.target_walks_on:
        scene_fields["target_waits_s"] = None if args.target_walks_on else args.target_waits
    if args.target_lead is not None:
        scene_fields["target_lead_m"] = args.target_lead or None
    if args.give_way is not None:
        scene_fields["people_give_way_s"] = args.give_way or None
    if args.people_clearance is not None:
        scene_fields["people_clearance_m"] = args.people_clearance
    if scene_fields:
        _override_scenes(scene_fields)
    sys.path.insert(0, str(Path(__file__).parent))
    import scene_table

    from uc_evt_bench import planned_oracle

    planned_oracle.ANGULAR_SCALE_DPS = args.turn_rate  # the oracle's full-rate turn per step
    if args.follow_within is not None:
        scene_table.PlannedOracle.FOLLOW_WITHIN_CM = args.follow_within or None
    if args.backs_up:
        scene_table.PlannedOracle = _backing_up(scene_table.PlannedOracle)
    for env_id in args.env:
        r = scene_table.oracle_run(env_id, args.target_speed, args.episodes, oracle="planned")
        print(f"top speed {args.top_speed} m/s, turn {args.turn_rate} deg/s, target x{args.target_factor[0]}-"
              f"{args.target_factor[1]} of {args.target_speed} m/s, scene fields {scene_fields or 'as described'}, "
              f"follow within {scene_table.PlannedOracle.FOLLOW_WITHIN_CM}, backs up {args.backs_up} | {env_id} | "
              f"SR {r['SR']:.2f} | hidden {100 * r['hidden']:.1f} % | failed {r['failed']}", flush=True)


def _backing_up(base):
    """``base`` (the planned oracle), backing up 0.5 m when a forward command is stuck."""
    import math

    import numpy as np

    class Variant(base):
        STUCK_STEPS, BACKUP_STEPS = 5, 5  # 0.5 s without moving, then 0.5 s (0.5 m) backwards

        def reset(self, seed=None):
            super().reset(seed)
            self.watch_xy, self.still, self.backing = None, 0, 0

        def act(self, observation, info):
            if self.backing:
                self.backing -= 1
                if not self.backing:
                    self.path, self.replan = [], 0  # plan afresh from where it backed up to
                return np.array([-1.0, 0.0], dtype=np.float32)
            action = super().act(observation, info)
            t = self.world.tracker
            moved = self.watch_xy is None or math.hypot(t.x - self.watch_xy[0], t.y - self.watch_xy[1]) > 0.02
            self.still = 0 if moved or action[0] <= 0.1 else self.still + 1
            self.watch_xy = (t.x, t.y)
            if self.still >= self.STUCK_STEPS:
                self.still, self.backing = 0, self.BACKUP_STEPS
            return action

    return Variant


def _override_scenes(fields: dict) -> None:
    """Patch scene loading so every scene description gets ``fields`` (SceneSpec field names)."""
    import dataclasses

    import uc_evt_bench.world.scene as scene

    load = scene.SceneSpec.load.__func__
    scene.SceneSpec.load = classmethod(lambda cls, path: dataclasses.replace(load(cls, path), **fields))


if __name__ == "__main__":
    main()
