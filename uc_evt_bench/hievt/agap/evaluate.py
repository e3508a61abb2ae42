"""Evaluation of a goal-box policy in the env, the goal read from ``info`` (an oracle aligner).

The goal the env's instruction sets, (goal_rho, goal_theta), is turned into the goal box exactly as in the
data, so this measures the policy alone; the HIEVT agent replaces this oracle by the LLM goal aligner.
"""

from __future__ import annotations

from typing import Callable

import gymnasium as gym
import numpy as np

from uc_evt_bench.data.records import goal_box, iou_reward

EVAL_SEED_BASE = 1_000_000  # evaluation seeds never meet the collection seeds (0, 1, ...)


def run_episode(env: gym.Env, seed: int, reset: Callable[[], None],
                act: Callable[[np.ndarray, tuple], np.ndarray]) -> dict:
    """One episode: AR is the env's return, ``iou`` the mean per-step IoU reward (equation 4)."""
    obs, info = env.reset(seed=seed)
    reset()
    ret, ious, length, done = 0.0, [], 0, False
    while not done:
        box = goal_box(info["goal_rho"], info["goal_theta"])
        obs, reward, terminated, truncated, info = env.step(act(obs["mask"], box))
        ret += float(reward)
        ious.append(iou_reward(box, info["target_bbox"]))
        length += 1
        done = terminated or truncated
    return {"return": ret, "length": length, "iou": float(np.mean(ious)), "end_reason": info["end_reason"]}


def evaluate(env: gym.Env, reset, act, episodes: int, seed_base: int = EVAL_SEED_BASE) -> dict[str, float]:
    """AR, EL, SR (episodes reaching the env's horizon) and mean IoU over ``episodes`` seeded episodes."""
    rows = [run_episode(env, seed_base + k, reset, act) for k in range(episodes)]
    horizon = env.unwrapped.max_steps
    return {"eval_AR": float(np.mean([r["return"] for r in rows])),
            "eval_EL": float(np.mean([r["length"] for r in rows])),
            "eval_SR": float(np.mean([r["length"] >= horizon for r in rows])),
            "eval_iou": float(np.mean([r["iou"] for r in rows]))}
