"""What-if runs of the feasibility oracle with the tracker's or the target's limits changed in this process only.

The benchmark's constants are the paper's: top speed 1 m/s (``LINEAR_SCALE_MPS``), turn rate 30°/s
(``ANGULAR_SCALE_DPS``), and the target's speed segments at ×0.8–1.2 of its nominal speed
(``WalkStyle.speed_factor``). This script patches them before any env is made, runs
``scene_table.PlannedOracle`` on seeds 1000, 1001, … and prints one line per scene, so one can see which
limit makes a scene infeasible. The oracle's PID keeps its normalised output, so with ``--top-speed`` its
speed in m/s scales by the same factor. Nothing here changes the registered envs.

``--target-waits AFTER MAX`` makes the target a user who waits for their follower: once it has been out of the
tracker's sight for AFTER seconds it stands still, for at most MAX seconds per disappearance.
``--people-clearance M`` makes people (the target too) plan over the cells where a disc of M metres fits
(0.3: only where the tracker fits; the benchmark's is 0.25). Two changes of the oracle, not the world:
``--follow-within CM`` caps its distance goal rho* at CM, and ``--backs-up`` makes it back up 0.5 m after
five steps of a forward command that did not move it.

Usage: python scripts/feasibility_whatif.py [--top-speed 1.5] [--turn-rate 30] [--target-factor 0.8 1.2]
       [--target-speed 1.0] [--target-waits 2 3] [--people-clearance 0.3] [--follow-within 250] [--backs-up]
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
    ap.add_argument("--target-waits", type=float, nargs=2, default=None, metavar=("AFTER_S", "MAX_S"),
                    help="the target stands still once hidden this long, for at most this long")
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

    if args.target_waits:
        _target_waits_for_follower(*args.target_waits)
    if args.people_clearance is not None:
        import uc_evt_bench.world.world as world

        world.PERSON_RADIUS_M = args.people_clearance  # the clearance World.reset gives the people's planner
    sys.path.insert(0, str(Path(__file__).parent))
    import scene_table

    scene_table.ANGULAR_SCALE_DPS = args.turn_rate  # the oracle's full-rate turn per step
    if args.follow_within is not None or args.backs_up:
        scene_table.PlannedOracle = _oracle_variant(scene_table.PlannedOracle, args.follow_within, args.backs_up)
    for env_id in args.env:
        r = scene_table.oracle_run(env_id, args.target_speed, args.episodes, planned=True)
        print(f"top speed {args.top_speed} m/s, turn {args.turn_rate} deg/s, target x{args.target_factor[0]}-"
              f"{args.target_factor[1]} of {args.target_speed} m/s, waits {args.target_waits}, people clearance "
              f"{args.people_clearance}, follow within {args.follow_within}, backs up {args.backs_up} | {env_id} | SR {r['SR']:.2f} | hidden "
              f"{100 * r['hidden']:.1f} % | failed {r['failed']}", flush=True)


def _oracle_variant(base, follow_within_cm, backs_up: bool):
    """``base`` (the planned oracle) with its distance goal capped and/or a back-up when stuck."""
    import math

    import numpy as np

    class Variant(base):
        STUCK_STEPS, BACKUP_STEPS = 5, 5  # 0.5 s without moving, then 0.5 s (0.5 m) backwards

        def reset(self, seed=None):
            super().reset(seed)
            self.last_xy, self.still, self.backing = None, 0, 0

        def act(self, observation, info):
            if follow_within_cm is not None:
                info = {**info, "goal_rho": min(info["goal_rho"], follow_within_cm)}
            if self.backing:
                self.backing -= 1
                if not self.backing:
                    self.path, self.replan = [], 0  # plan afresh from where it backed up to
                return np.array([-1.0, 0.0], dtype=np.float32)
            action = super().act(observation, info)
            if backs_up:
                t = self.world.tracker
                moved = self.last_xy is None or math.hypot(t.x - self.last_xy[0], t.y - self.last_xy[1]) > 0.02
                self.still = 0 if moved or action[0] <= 0.1 else self.still + 1
                self.last_xy = (t.x, t.y)
                if self.still >= self.STUCK_STEPS:
                    self.still, self.backing = 0, self.BACKUP_STEPS
            return action

    return Variant


def _target_waits_for_follower(after_s: float, max_s: float) -> None:
    """Patch the env so the target holds still while hidden for ``after_s`` .. ``after_s + max_s`` seconds."""
    import uc_evt_bench.envs.tracking_env as tracking_env
    import uc_evt_bench.world.walker as walker

    walk = walker.Walker.step

    def walker_step(self, dt, planner, rng, tracker_xy=None):
        if getattr(self, "holding", False):
            self.speed_mps = 0.0
            return
        walk(self, dt, planner, rng, tracker_xy)

    env_step = tracking_env.UCEVTEnv.step

    def step(self, action):
        hidden_s = self.lost_steps * tracking_env.DT_S
        self.world.target.walker.holding = after_s <= hidden_s < after_s + max_s
        return env_step(self, action)

    walker.Walker.step, tracking_env.UCEVTEnv.step = walker_step, step


if __name__ == "__main__":
    main()
