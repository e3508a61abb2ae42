"""Feasibility of the task: the privileged state-PID oracle's SR, AR and end reasons per target speed.

Episodes use seeds 1000, 1001, ... so every figure can be replayed.
Usage: python scripts/oracle_sr.py [--env UCEVT-FlexibleRoom-v0] [--episodes 50] [--speeds 0.5 1.0 2.0]
"""

from __future__ import annotations

import argparse
from collections import Counter

import gymnasium as gym
import numpy as np

import uc_evt_bench  # noqa: F401  (registers the envs)
from uc_evt_bench.oracle import StatePIDOracle

FIRST_SEED = 1000


def run(env_id: str, speed: float, episodes: int) -> dict:
    env = gym.make(env_id, target_speed_mps=speed)
    agent = StatePIDOracle()
    reasons, returns, failed = Counter(), [], []
    for k in range(episodes):
        obs, info = env.reset(seed=FIRST_SEED + k)
        agent.reset(FIRST_SEED + k)
        done, total = False, 0.0
        while not done:
            obs, r, term, trunc, info = env.step(agent.act(obs, info))
            total += r
            done = term or trunc
        reasons[info["end_reason"]] += 1
        returns.append(total)
        if info["end_reason"] != "max_steps":
            failed.append((FIRST_SEED + k, info["step"], info["end_reason"]))
    env.close()
    return {"speed": speed, "SR": reasons["max_steps"] / episodes, "AR": float(np.mean(returns)),
            "reasons": dict(reasons), "failed": failed}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="UCEVT-FlexibleRoom-v0")
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.5, 1.0, 2.0])
    args = ap.parse_args()
    for speed in args.speeds:
        r = run(args.env, speed, args.episodes)
        print(f"{args.env} speed {speed:.1f} m/s: SR {r['SR']:.2f}  AR {r['AR']:.1f}  ends {r['reasons']}  "
              f"failed (seed, step, reason) {r['failed']}", flush=True)


if __name__ == "__main__":
    main()
