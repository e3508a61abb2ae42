"""Speed of every scene: steps/s per process at 64 × 64, the ratio to a bare render of the same view, and box count.

A table over ``scripts/bench_env.py``'s ``bench`` (oracle actions, steps timed
around ``env.step``, a bare ``getCameraImage`` of the same view timed after
each step, resets timed apart), and steps per second of the process's own CPU
time, which other processes on a shared machine move much less than wall time.
Compare rows of one run, not runs.
Usage: python scripts/bench_scenes.py [--env ID ...] [--steps 1500] [--size 64]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import pybullet as p

import uc_evt_bench
from uc_evt_bench.oracle import StatePIDOracle

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_env import bench  # noqa: E402


def boxes(env_id: str) -> int:
    """Boxes the renderer draws in the scene after a reset (people and cars included)."""
    env = gym.make(env_id)
    env.reset(seed=0)
    client = env.unwrapped.world.client
    n = sum(len(p.getVisualShapeData(b, physicsClientId=client)) for b in range(p.getNumBodies(physicsClientId=client)))
    env.close()
    return n


def cpu_steps_per_s(env_id: str, steps: int, size: int) -> float:
    """Steps per second of this process's CPU time (oracle actions): unlike wall time, not slowed by other
    processes sharing the machine."""
    env, agent = gym.make(env_id, obs_size=size), StatePIDOracle()
    obs, info = env.reset(seed=0)
    agent.reset()
    cpu, episode = 0.0, 0
    for _ in range(steps):
        action = agent.act(obs, info)
        start = time.process_time()
        obs, _r, term, trunc, info = env.step(action)
        cpu += time.process_time() - start
        if term or trunc:
            episode += 1
            obs, info = env.reset(seed=episode)
            agent.reset()
    env.close()
    return steps / cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", nargs="+", default=uc_evt_bench.env_ids())
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--size", type=int, default=64)
    args = ap.parse_args()
    print(f"{args.steps} oracle steps per scene at {args.size} x {args.size}")
    print("| scene | boxes | steps per CPU-s | steps/s (wall) | step ms | bare render ms | step / render | reset ms |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for env_id in args.env:
        r = bench(env_id, args.steps, args.size)
        cpu = cpu_steps_per_s(env_id, args.steps, args.size)
        print(f"| {env_id} | {boxes(env_id)} | {cpu:.0f} | {r['steps_per_s']:.0f} | {r['step_ms']:.2f} | "
              f"{r['bare_render_ms']:.2f} | {r['ratio']:.2f} | {r['reset_ms']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
