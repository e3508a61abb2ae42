"""Training-style throughput: env steps/s of one env and of gymnasium's sync and async vector envs.

Every env takes seeded uniform random actions, as an RL learner explores early on, so episodes end often (a random
agent's lasts about 120 steps in FlexibleRoom) and the resets, a vector env's autoresets, are part of the time.
Only ``step`` is timed, after ``--warmup`` steps; a step of a vector env of N counts as N env steps.
Usage: python scripts/bench_vector.py [--env UCEVT-FlexibleRoom-v0] [--steps 3000] [--num-envs 2]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import uc_evt_bench  # noqa: F401


def env_steps_per_s(make, batch: int, steps: int, warmup: int, seed: int = 0) -> float:
    """Env steps/s of ``make()``'s env, stepped ``steps`` times after ``warmup``; ``batch`` envs per step."""
    env = make()
    rng = np.random.default_rng(seed)
    shape = (batch, 2) if batch > 1 else (2,)
    env.reset(seed=seed)
    spent = 0.0
    for k in range(warmup + steps):
        action = rng.uniform(-1, 1, shape).astype(np.float32)
        start = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        if batch == 1 and (terminated or truncated):
            env.reset()  # timed, as a vector env's autoreset is
        spent += time.perf_counter() - start if k >= warmup else 0.0
    env.close()
    return batch * steps / spent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="UCEVT-FlexibleRoom-v0")
    ap.add_argument("--steps", type=int, default=3000, help="timed steps of each env or vector env")
    ap.add_argument("--warmup", type=int, default=100)
    ap.add_argument("--num-envs", type=int, default=2)
    args = ap.parse_args()
    n = args.num_envs
    runs = {
        "one env (gym.make)": (lambda: gym.make(args.env), 1),
        f"sync vector env of {n}": (lambda: gym.make_vec(args.env, num_envs=n, vectorization_mode="sync"), n),
        f"async vector env of {n}": (lambda: gym.make_vec(args.env, num_envs=n, vectorization_mode="async"), n),
    }
    print(f"{args.env}, random actions, {args.steps} timed steps each")
    print("| env | env steps/s |\n|---|---|")
    for name, (make, batch) in runs.items():
        print(f"| {name} | {env_steps_per_s(make, batch, args.steps, args.warmup):.0f} |", flush=True)


if __name__ == "__main__":
    main()
