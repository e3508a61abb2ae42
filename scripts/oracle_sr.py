"""Feasibility of the task: the privileged state-PID oracle's SR, AR and end reasons per target speed.

Episodes use seeds 1000, 1001, ... so every figure can be replayed. ``--oracle planned`` runs the feasibility oracle
instead, ``--oracle pid-planned`` the planned teacher of ``data.collect --expert pid-planned``; ``--scene`` builds the
env's world from another scene file, e.g. the training-only ``flexible_room_occluders``.
Usage: python scripts/oracle_sr.py [--env UCEVT-FlexibleRoom-v0] [--episodes 50] [--speeds 0.5 1.0 2.0]
       [--oracle pid] [--scene NAME]
"""

from __future__ import annotations

import argparse

from scene_table import FIRST_SEED, oracle_run  # the same seeded oracle loop as the scenes table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="UCEVT-FlexibleRoom-v0")
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.5, 1.0, 2.0])
    ap.add_argument("--oracle", choices=["pid", "planned", "pid-planned"], default="pid")
    ap.add_argument("--scene", default=None, help="a scene file's name for the env's world (default: the env's own)")
    args = ap.parse_args()
    env_kwargs = {} if args.scene is None else {"scene": args.scene}
    scene = args.scene or "the env's own"
    print(f"seeds {FIRST_SEED}-{FIRST_SEED + args.episodes - 1}, oracle {args.oracle}, scene {scene}")
    for speed in args.speeds:
        r = oracle_run(args.env, speed, args.episodes, oracle=args.oracle, **env_kwargs)
        print(f"{args.env} speed {speed:.1f} m/s: SR {r['SR']:.2f}  AR {r['AR']:.1f}  "
              f"hidden {100 * r['hidden']:.1f} %  ends {r['reasons']}  failed (seed, step, reason) {r['failed']}",
              flush=True)


if __name__ == "__main__":
    main()
