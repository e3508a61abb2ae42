"""An agent's commands against the paper's state PID's on the same steps: a replay diagnostic.

Runs an agent on a protocol's seeded episodes (the runner's jobs, as ``loss_causes.py`` does) and, on every step,
asks the privileged state PID (the teacher of AGAP's data, without its noise) what it would command from the same
state; the PID's answer is only recorded, the agent's action is the one taken. Two tables:

- by bearing error theta - theta* while the target is visible: the mean turn and forward commands of each;
- with the target out of the side (not visible, more than 45° off the heading), by how long it has been gone:
  the mean turn *towards* it. The PID reads the bearing from the state, so it turns on at full rate; an agent
  has only its memory of where the target left.

    python scripts/teacher_gap.py --agent hievt --protocol speed --conditions speed=2.0 --episodes 20 --seed 7000000

``--agent-kwargs`` is the runner's: a JSON object for the agent's class or function.
"""

from __future__ import annotations

import argparse

import numpy as np

import uc_evt_bench  # noqa: F401  (registers the envs)
from uc_evt_bench.oracle import StatePIDOracle
from uc_evt_bench.refusals import Refused
from uc_evt_bench.runner.loading import build, resolve
from uc_evt_bench.runner.protocols import EVALUATION_SEED, make_jobs, parse_kwargs
from uc_evt_bench.runner.replay import EpisodeReplay
from uc_evt_bench.task.reward import VIEW_HALF_ANGLE_DEG

BEARING_BINS_DEG = (-90, -30, -15, -5, 5, 15, 30, 90)
GONE_BINS_STEPS = (1, 5, 15, 60)


def replay(agent, job) -> tuple[list, list]:
    """One episode: (bearing error, agent turn, PID turn, agent forward, PID forward) on visible steps, and
    (steps gone, agent turn towards the target, PID turn towards it) on steps with the target out of the side."""
    episode, teacher = EpisodeReplay(agent, job), StatePIDOracle()
    teacher.reset()
    seen, gone, steps_gone = [], [], 0
    for obs, info, action in episode:
        if action is None:  # the end: no command follows
            break
        pid = teacher.act(obs, info)
        steps_gone = 0 if info["target_visible"] else steps_gone + 1
        if info["target_visible"]:
            seen.append((info["theta"] - info["goal_theta"], action[1], pid[1], action[0], pid[0]))
        elif abs(info["theta"]) > VIEW_HALF_ANGLE_DEG:
            side = np.sign(info["theta"])
            gone.append((steps_gone, side * action[1], side * pid[1]))
    episode.close()
    return seen, gone


def bin_rows(rows: np.ndarray, edges, columns) -> list[str]:
    """Table rows: per bin of column 0, the count and the mean of each of ``columns``."""
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = (rows[:, 0] >= lo) & (rows[:, 0] < hi) if len(rows) else np.zeros(0, bool)
        if inside.any():
            means = " | ".join(f"{rows[inside, c].mean():+.2f}" for c in columns)
            out.append(f"| {lo} to {hi} | {int(inside.sum())} | {means} |")
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agent", required=True, help="as for python -m uc_evt_bench.run")
    ap.add_argument("--agent-kwargs", default=None, help="as for the runner (JSON)")
    ap.add_argument("--protocol", default="speed")
    ap.add_argument("--scenes", default="all")
    ap.add_argument("--conditions", default=None, help="comma list of condition labels to keep, e.g. speed=2.0")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=EVALUATION_SEED)
    args = ap.parse_args(argv)
    keep = None if args.conditions is None else set(args.conditions.split(","))
    try:
        jobs = [j for j in make_jobs(args.protocol, args.scenes, args.episodes, args.seed)
                if keep is None or j.condition.label in keep]
        if not jobs:
            raise Refused(f"no episodes: --conditions {args.conditions!r} names none of the {args.protocol} "
                          "protocol's conditions")
        kwargs = parse_kwargs(args.agent_kwargs, "--agent-kwargs")
        agent = build(resolve(args.agent, kwargs))
    except Refused as e:
        raise SystemExit(f"error: {e}") from None
    seen, gone = [], []
    for job in jobs:
        s, g = replay(agent, job)
        seen += s
        gone += g
    seen, gone = np.array(seen).reshape(-1, 5), np.array(gone).reshape(-1, 3)
    given = f" {args.agent_kwargs}" if kwargs else ""
    print(f"{args.agent}{given} against the state PID, {args.protocol} {args.conditions or 'all conditions'}, "
          f"{len(jobs)} episodes from seed {args.seed}")
    print("\n| theta - theta* [deg], target visible | steps | agent turn | PID turn | agent forward | PID forward |")
    print("|---|---|---|---|---|---|")
    print("\n".join(bin_rows(seen, BEARING_BINS_DEG, (1, 2, 3, 4))))
    print("\n| steps since the target left the side | steps | agent turn towards it | PID turn towards it |")
    print("|---|---|---|---|")
    print("\n".join(bin_rows(gone, GONE_BINS_STEPS, (1, 2))))


if __name__ == "__main__":
    main()
