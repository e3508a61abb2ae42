"""Speed of every scene: steps/s per process at 64 × 64, the ratio to a bare render of the same view, and box count.

A table over ``scripts/bench_env.py``'s ``bench`` (oracle actions, steps timed
around ``env.step``, a bare ``getCameraImage`` of the same view timed after
each step, resets timed apart). The machine's load moves every figure; compare
rows of one run, not runs.
Usage: python scripts/bench_scenes.py [--env ID ...] [--steps 1500] [--size 64]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import pybullet as p

import uc_evt_bench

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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", nargs="+", default=uc_evt_bench.env_ids())
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--size", type=int, default=64)
    args = ap.parse_args()
    print(f"{args.steps} oracle steps per scene at {args.size} x {args.size}")
    print("| scene | boxes | steps/s | step ms | bare render ms | step / render | reset ms |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for env_id in args.env:
        r = bench(env_id, args.steps, args.size)
        print(f"| {env_id} | {boxes(env_id)} | {r['steps_per_s']:.0f} | {r['step_ms']:.2f} | {r['bare_render_ms']:.2f} | "
              f"{r['ratio']:.2f} | {r['reset_ms']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
