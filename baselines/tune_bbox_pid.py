"""Grid search of the bbox-PID gains on tuning seeds (0..N-1), disjoint from the evaluation seeds (1 000 000+).

    python -m baselines.tune_bbox_pid --episodes 8 --workers 2

Prints AR/EL/SR of every candidate, best last; the winner goes into
``baselines.bbox_pid.TUNED_*_GAINS`` and the figures into docs/runner.md.
"""

from __future__ import annotations

import argparse
import itertools
from multiprocessing import get_context

import numpy as np

from baselines.bbox_pid import PAPER, BBoxPID, BBoxPIDConfig
from uc_evt_bench.oracle import PIDGains
from uc_evt_bench.runner.episode import make_env, run_episode
from uc_evt_bench.runner.metrics import summarise
from uc_evt_bench.runner.protocols import make_jobs

# the first round; the second was --speed 6 10 15 --angle 0.7 1 1.4
SPEED_KP, ANGLE_KP = (1.0, 3.0, 6.0), (0.5, 1.0, 2.0)


def candidates(speed_kp=SPEED_KP, angle_kp=ANGLE_KP) -> list[BBoxPIDConfig]:
    # Ki and Kd scale with Kp (Ki = Kp / 10, Kd = Kp / 50 and Kp / 20) so one number per controller is searched.
    grid = [BBoxPIDConfig(PIDGains(s, 0.1 * s, 0.02 * s), PIDGains(a, 0.05 * a, 0.05 * a))
            for s, a in itertools.product(speed_kp, angle_kp)]
    return [PAPER, *grid]


def _score(args: tuple[BBoxPIDConfig, object]) -> dict:
    config, job = args
    env = make_env(job)
    try:
        return run_episode(BBoxPID(config), "bbox-pid", env, job)
    finally:
        env.close()


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--episodes", type=int, default=8)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--speed", type=float, nargs="+", default=SPEED_KP, help="speed Kp values [cm/s per px²]")
    p.add_argument("--angle", type=float, nargs="+", default=ANGLE_KP, help="angle Kp values [deg/s per px]")
    args = p.parse_args()
    jobs = make_jobs("main", "FlexibleRoom", args.episodes, seed=0)
    configs = candidates(args.speed, args.angle)
    with get_context("spawn").Pool(args.workers) as pool:
        records = pool.map(_score, [(c, j) for c in configs for j in jobs])
    rows = []
    for k, config in enumerate(configs):
        agg = summarise(records[k * len(jobs):(k + 1) * len(jobs)])
        rows.append((agg["AR"], agg["EL"], agg["SR"], config))
    for ar, el, sr, config in sorted(rows, key=lambda r: r[0]):
        print(f"AR {ar:6.1f}  EL {el:5.1f}  SR {sr:.2f}  speed {config.speed}  angle {config.angle}")
    print("mean EL of all candidates", np.mean([r[1] for r in rows]))


if __name__ == "__main__":
    main()
