"""Time one AGAP control step (mask + goal box → action, LSTM state carried) on one CPU thread.

Masks come from a seeded FlexibleRoom rollout of the state-PID oracle (collected before timing), the goal
box from the instruction in force; only ``AGAPPolicy.act`` is timed, ``--steps`` times after ``--warmup``.
``--reflexes`` adds ``hievt-search``'s reflexes to the timed step (``no-slide``: without the wall slide), and
``--env`` takes the masks from another scene. ``--against-modules`` also times, step by step in turn with
``act`` (so both meet the same load on the machine), the same step through the torch modules themselves
(``trunk.aligner``, ``nn.LSTM``, ``actor.net``: ``act`` before session 26), and checks that both give the
same actions.

Usage: python scripts/bench_agap.py [--weights envs_assets/weights/agap_flexibleroom.pt] [--steps 3000]
       [--reflexes none|all|no-slide] [--env UCEVT-Suburb-v0] [--against-modules]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch

import uc_evt_bench  # noqa: F401
from uc_evt_bench.data.records import goal_box
from uc_evt_bench.hievt.agap.inputs import grey, network_input_np
from uc_evt_bench.hievt.agap.networks import channels_last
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


@torch.inference_mode()
def module_step(policy, mask: np.ndarray, box) -> np.ndarray:
    """One control step of ``policy`` through its torch modules (``AGAPPolicy.act`` until session 26)."""
    g = grey(mask)
    seen = None if policy._last_seen is None else policy._last_seen.update(g)
    x, goal = network_input_np(policy.cfg.goal_input, mask, box, policy.cfg.mask_input, seen, grey_mask=g)
    goal = None if goal is None else torch.from_numpy(goal)[None]
    z = policy.trunk.aligner(channels_last(torch.from_numpy(x)[None]), goal)
    h, policy._state = policy.trunk.lstm(z[None], policy._state)
    mean = policy.actor.net(h[0, 0])[: policy.cfg.action_dim]
    return policy._env_command(torch.tanh(mean).numpy())


def summary(what: str, env: str, ms: np.ndarray) -> str:
    return (f"{what}, {env}, 1 thread, {len(ms)} steps: median {np.median(ms):.3f} ms, "
            f"p90 {np.percentile(ms, 90):.3f} ms, mean {ms.mean():.3f} ms ({1000.0 / ms.mean():.0f} steps/s)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--weights", default=str(DEFAULT_WEIGHTS))
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--reflexes", choices=("none", "all", "no-slide"), default="none")
    ap.add_argument("--env", default="UCEVT-FlexibleRoom-v0", help="the scene the masks come from")
    ap.add_argument("--against-modules", action="store_true",
                    help="also time the step through the torch modules, in turn with act, and compare actions")
    args = ap.parse_args()
    if args.against_modules and args.reflexes != "none":
        ap.error("--against-modules times AGAP alone: leave --reflexes at none")
    policy = load_control_policy(args.weights)  # the agents' way: one torch thread
    reflexes = None if args.reflexes == "none" else SearchReflexes(wall_slide=args.reflexes == "all")
    frames = rollout(args.steps + args.warmup, env_id=args.env)
    reference = load_control_policy(args.weights) if args.against_modules else None
    policy.reset()
    if reference is not None:
        reference.reset()
    times, module_times, differ = [], [], 0
    for k, (mask, box) in enumerate(frames):
        t0 = time.perf_counter()
        action = policy.act(mask, box)
        if reflexes is not None:
            reflexes.act(mask, action)
        t1 = time.perf_counter()
        if reference is not None:
            differ += not np.array_equal(module_step(reference, mask, box), action)
            module_times.append(time.perf_counter() - t1)
        if k >= args.warmup:
            times.append(t1 - t0)
    what = "AGAP step" if reflexes is None else f"AGAP + reflexes ({args.reflexes}) step"
    print(summary(what, args.env, np.array(times) * 1000.0))
    if reference is not None:
        print(summary("the same through the modules", args.env, np.array(module_times[args.warmup:]) * 1000.0))
        print(f"actions that differ: {differ} of {len(frames)}")


if __name__ == "__main__":
    main()
