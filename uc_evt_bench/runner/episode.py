"""Running one seeded episode of an agent and turning it into a plain record.

Real-time mode charges the agent's compute time in simulated time: the env
steps at 10 Hz, and an action that took L seconds to compute arrives after
``ceil(L / DT) - 1`` further steps, which repeat the previous action (the
tracker stands still before its first action). A 10 Hz agent thus loses
nothing, OpenVLA at 8 FPS (0.125 s) loses 1 step per decision and GPT-4o at
0.38 FPS (2.6 s) 26.
"""

from __future__ import annotations

import json
import math
import time
import traceback
from dataclasses import dataclass
from typing import Any, Sequence

import gymnasium as gym
import numpy as np

from uc_evt_bench.agents.protocol import act_function, attach_function
from uc_evt_bench.envs.arguments import check_env
from uc_evt_bench.envs.tracking_env import DT_S
from uc_evt_bench.refusals import Refused
from uc_evt_bench.runner.mkl_branch import check_branch
from uc_evt_bench.runner.protocols import EpisodeJob

TIMING_KEY = "timing"  # the only part of a record that depends on the machine and its load


class AgentError(RuntimeError):
    """The agent raised or returned something the env cannot take; the message names the agent and episode."""


@dataclass(frozen=True)
class Clock:
    """How the agent's compute time is charged: not at all, as measured (``realtime``), or fixed (``latency_s``)."""

    realtime: bool = False
    latency_s: float | None = None  # [s] a fixed compute time per decision, for models that run elsewhere

    def __post_init__(self):
        if self.latency_s is not None and not (math.isfinite(self.latency_s) and self.latency_s >= 0):
            raise Refused(f"--latency must be a non-negative number of seconds, got {self.latency_s!r}")

    @property
    def charged(self) -> bool:
        return self.realtime or self.latency_s is not None

    def as_dict(self) -> dict:
        return {"realtime": self.realtime, "latency_s": self.latency_s}


def stale_steps(latency_s: float, dt_s: float = DT_S) -> int:
    """Env steps that pass with the previous action while the agent computes for ``latency_s`` seconds."""
    return max(0, math.ceil(latency_s / dt_s - 1e-9) - 1)  # 1e-9: 0.2 s / 0.1 s must stay 2, not 2.0000000004


def make_env(job: EpisodeJob, rgb: bool = False, render_mode: str | None = None) -> gym.Env:
    """The job's env; ``rgb`` adds the first-person view to the observation (for an agent that
    ``observes_rgb``), which changes nothing else in the episode; ``render_mode`` as the env's (videos)."""
    extra = {**({"rgb": True} if rgb else {}), **({"render_mode": render_mode} if render_mode else {})}
    return gym.make(job.condition.env_id, **job.env_kwargs(), **extra)  # the env keeps its own horizon


def check_env_arguments(jobs: Sequence[EpisodeJob]) -> None:
    """Make and reset each condition's env once, with the run's ``--env-kwargs``, so that a bad one is one clear
    :class:`Refused` here, before any episode, rather than a traceback from every worker."""
    firsts: dict = {}
    for job in jobs:
        firsts.setdefault(job.condition, job)
    for job in firsts.values():
        if job.extra_kwargs:
            try:
                check_env(job.condition.env_id, job.env_kwargs(), job.seed)
            except ValueError as e:
                raise Refused(f"--env-kwargs {json.dumps(dict(job.extra_kwargs))} on {job.condition.key}: {e}") \
                    from None


def _checked(action: Any, agent_name: str, step: str) -> np.ndarray:
    """``action`` as the env's float32 pair, or an AgentError naming the agent, the episode and the step."""
    try:
        a = np.asarray(action, dtype=np.float32)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != (2,) or not np.all(np.isfinite(a)):
        raise AgentError(f"agent {agent_name!r} returned {action!r} in act() at {step}; an action is 2 finite "
                         "numbers [linear, angular] in [-1, 1]")
    return a


def run_episode(agent: Any, agent_name: str, env: gym.Env, job: EpisodeJob, clock: Clock = Clock()) -> dict:
    """Play one episode of ``job`` and return its record (see docs/runner.md for the keys)."""
    where = f"{job.condition.env_id} [{job.condition.label}] seed {job.seed}"
    act = act_function(agent)
    started = time.perf_counter()
    try:
        agent.reset(seed=job.seed)
    except Exception as e:
        raise AgentError(f"agent {agent_name!r} raised {type(e).__name__}: {e} in reset() of {where}\n"
                         f"{traceback.format_exc()}") from None
    obs, info = env.reset(seed=job.seed)
    attach = attach_function(agent)
    if attach is not None:
        try:
            attach(env)
        except Exception as e:
            raise AgentError(f"agent {agent_name!r} raised {type(e).__name__}: {e} in attach() of {where}\n"
                             f"{traceback.format_exc()}") from None
    reset_info = info
    previous = np.zeros(2, dtype=np.float32)  # the tracker stands still until its first action arrives
    length, total, decisions, stale, act_s = 0, 0.0, 0, 0, []
    done = False
    while not done:
        t0 = time.perf_counter()
        try:
            raw = act(obs, info)
        except Exception as e:
            raise AgentError(f"agent {agent_name!r} raised {type(e).__name__}: {e} in act() at step {length} of "
                             f"{where}\n{traceback.format_exc()}") from None
        act_s.append(time.perf_counter() - t0)
        action = _checked(raw, agent_name, f"step {length} of {where}")
        decisions += 1
        lag = act_s[-1] if clock.realtime else clock.latency_s if clock.latency_s is not None else 0.0
        for _ in range(stale_steps(lag)):
            obs, reward, terminated, truncated, info = env.step(previous)
            length, total, stale = length + 1, total + float(reward), stale + 1
            if terminated or truncated:
                done = True
                break
        if done:
            break
        obs, reward, terminated, truncated, info = env.step(action)
        length, total, previous = length + 1, total + float(reward), action
        done = terminated or truncated
    # After the episode, so that an agent whose torch first computed in act() is checked too; a record played
    # in another rounding mode than its file will say is not handed back.
    check_branch()
    unwrapped = env.unwrapped
    ms = np.asarray(act_s) * 1000.0
    return {
        "env_id": job.condition.env_id,
        "env_version": env.spec.version if env.spec is not None else None,
        "condition": job.condition.label,
        "env_kwargs": job.env_kwargs(),
        "index": job.index,
        "seed": job.seed,
        "max_steps": int(unwrapped.max_steps),
        "length": length,
        "return": total,
        "end_reason": info.get("end_reason") or ("max_steps" if length >= unwrapped.max_steps else None),
        "schedule": [list(row) for row in reset_info["schedule"]],
        "target_speed_mps": float(reset_info["target_speed_mps"]),
        "decisions": decisions,
        "stale_steps": stale,
        TIMING_KEY: timing_summary(ms, time.perf_counter() - started),
    }


def timing_summary(act_ms: np.ndarray, episode_s: float) -> dict[str, float]:
    """An episode's act times (ms) and wall time (s), to the microsecond and the millisecond: the digits beyond are
    the clock's noise, and written out in full they were over half of a leaderboard entry's compressed bytes."""
    return {"act_ms_mean": round(float(act_ms.mean()), 3), "act_ms_p50": round(float(np.percentile(act_ms, 50)), 3),
            "act_ms_p95": round(float(np.percentile(act_ms, 95)), 3), "act_ms_max": round(float(act_ms.max()), 3),
            "episode_s": round(float(episode_s), 3)}
