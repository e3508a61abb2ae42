"""Time one AGAP control step (mask + goal box → action, LSTM state carried) on one CPU thread.

Masks come from a seeded FlexibleRoom rollout of the state-PID oracle (collected before timing), the goal
box from the instruction in force; only ``AGAPPolicy.act`` is timed, ``--steps`` times after ``--warmup``.
``--reflexes`` adds ``hievt-search``'s reflexes to the timed step (``no-slide``: without the wall slide), and
``--env`` takes the masks from another scene.

Usage: python scripts/bench_agap.py [--weights envs_assets/weights/agap_flexibleroom.pt] [--steps 3000]
       [--reflexes none|all|no-slide] [--env UCEVT-Suburb-v0]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import uc_evt_bench  # noqa: F401
from uc_evt_bench.data.records import goal_box
from uc_evt_bench.hievt.agap.policy import load_control_policy
from uc_evt_bench.hievt.agent import DEFAULT_WEIGHTS
from uc_evt_bench.hievt.search import SearchReflexes
from uc_evt_bench.oracle import StatePIDOracle


def rollout(steps: int, seed: int = 0, env_id: str = "UCEVT-FlexibleRoom-v0") -> list[tuple[np.ndarray, tuple]]:
    env, oracle = gym.make(env_id), StatePIDOracle()
    frames, k = [], 0
    while len(frames) < steps:
        obs, info = env.reset(seed=seed + k)
        oracle.reset()
        done = False
        while not done and len(frames) < steps:
            frames.append((obs["mask"], goal_box(info["goal_rho"], info["goal_theta"])))
            obs, _r, term, trunc, info = env.step(oracle.act(obs, info))
            done = term or trunc
        k += 1
    env.close()
    return frames


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--weights", default=str(DEFAULT_WEIGHTS))
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--reflexes", choices=("none", "all", "no-slide"), default="none")
    ap.add_argument("--env", default="UCEVT-FlexibleRoom-v0", help="the scene the masks come from")
    args = ap.parse_args()
    policy = load_control_policy(args.weights)  # the agents' way: one torch thread
    reflexes = None if args.reflexes == "none" else SearchReflexes(wall_slide=args.reflexes == "all")
    frames = rollout(args.steps + args.warmup, env_id=args.env)
    policy.reset()
    times = []
    for k, (mask, box) in enumerate(frames):
        t0 = time.perf_counter()
        action = policy.act(mask, box)
        if reflexes is not None:
            reflexes.act(mask, action)
        if k >= args.warmup:
            times.append(time.perf_counter() - t0)
    ms = np.array(times) * 1000.0
    what = "AGAP step" if reflexes is None else f"AGAP + reflexes ({args.reflexes}) step"
    print(f"{what}, {args.env}, 1 thread, {len(ms)} steps: median {np.median(ms):.3f} ms, p90 {np.percentile(ms, 90):.3f} ms, "
          f"mean {ms.mean():.3f} ms ({1000.0 / ms.mean():.0f} steps/s)")


if __name__ == "__main__":
    main()
