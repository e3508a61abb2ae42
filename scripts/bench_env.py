"""Env speed: steps/s per process and the ratio of one env step to a bare getCameraImage of the same view.

Each step is timed around ``env.step`` (as made by ``gymnasium.make``, wrappers
included); right after it, the same camera view is rendered once more with
nothing but ``getCameraImage`` and timed. Actions come from the state-PID
oracle (its compute is outside the timed part), so episodes run long as in
evaluation; resets are timed apart.
Usage: python scripts/bench_env.py [--env UCEVT-FlexibleRoom-v0] [--steps 3000] [--size 64]
"""

from __future__ import annotations

import argparse
import math
import time

import gymnasium as gym
import numpy as np
import pybullet as p

import uc_evt_bench
from uc_evt_bench.geometry import CAMERA_HEIGHT_M
from uc_evt_bench.oracle import StatePIDOracle


def bare_render(world, size: int) -> float:
    """Seconds for one getCameraImage of the tracker's current view, nothing else."""
    t = world.tracker
    eye = (t.x, t.y, world.scene.grid.ground(t.x, t.y) + CAMERA_HEIGHT_M)
    view = p.computeViewMatrix(eye, (eye[0] + math.cos(t.yaw), eye[1] + math.sin(t.yaw), eye[2]), (0, 0, 1),
                               physicsClientId=world.client)
    start = time.perf_counter()
    p.getCameraImage(size, size, view, world.camera.projection, renderer=p.ER_TINY_RENDERER,
                     physicsClientId=world.client, **world.scene.light)
    return time.perf_counter() - start


def bench(env_id: str, steps: int, size: int, seed: int = 0) -> dict:
    env = gym.make(env_id, obs_size=size)
    world = env.unwrapped.world
    agent = StatePIDOracle()
    step_s, render_s, reset_s = [], [], []
    episode = 0
    obs, info = None, None
    done = True
    while len(step_s) < steps:
        if done:
            start = time.perf_counter()
            obs, info = env.reset(seed=seed + episode)
            reset_s.append(time.perf_counter() - start)
            agent.reset()
            episode += 1
        action = agent.act(obs, info)
        start = time.perf_counter()
        obs, _, term, trunc, info = env.step(action)
        step_s.append(time.perf_counter() - start)
        render_s.append(bare_render(world, size))
        done = term or trunc
    env.close()
    step, render = float(np.mean(step_s)), float(np.mean(render_s))
    return {"env_id": env_id, "size": size, "steps": steps, "episodes": episode, "steps_per_s": 1.0 / step,
            "step_ms": step * 1e3, "bare_render_ms": render * 1e3, "ratio": step / render,
            "reset_ms": float(np.mean(reset_s)) * 1e3}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="UCEVT-FlexibleRoom-v0", help="an id, or 'all' for every registered id")
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--size", type=int, default=64)
    args = ap.parse_args()
    ids = uc_evt_bench.env_ids() if args.env == "all" else [args.env]
    print(f"{'env':32s} {'steps/s':>8s} {'step ms':>8s} {'render ms':>9s} {'ratio':>6s} {'reset ms':>8s}")
    for env_id in ids:
        r = bench(env_id, args.steps, args.size)
        print(f"{r['env_id']:32s} {r['steps_per_s']:8.0f} {r['step_ms']:8.3f} {r['bare_render_ms']:9.3f} "
              f"{r['ratio']:6.2f} {r['reset_ms']:8.1f}")


if __name__ == "__main__":
    main()
