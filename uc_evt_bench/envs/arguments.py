"""Checking env arguments once, up front, where a command would otherwise fail in every worker process."""

from __future__ import annotations

import inspect

import gymnasium as gym

from uc_evt_bench.envs.tracking_env import UCEVTEnv


def check_env(env_id: str, kwargs: dict, seed: int) -> None:
    """Make ``env_id`` with ``kwargs`` and reset it with ``seed``; an unknown env id, an argument the env does not
    take or a value out of its range is a ``ValueError`` saying so."""
    takes = [name for name in inspect.signature(UCEVTEnv.__init__).parameters if name != "self"]
    unknown = sorted(set(kwargs) - set(takes))
    if unknown:
        raise ValueError(f"the env takes no argument {', '.join(map(repr, unknown))}; it takes {', '.join(takes)} "
                         "(UCEVTEnv's docstring, \"Arguments\")")
    try:
        env = gym.make(env_id, **kwargs)
        try:
            env.reset(seed=seed)
        finally:
            env.close()
    except (gym.error.Error, TypeError, ValueError) as e:
        raise ValueError(str(e)) from None
