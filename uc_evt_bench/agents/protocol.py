"""The agent protocol every runner, baseline and third-party agent shares."""

from __future__ import annotations

from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Agent(Protocol):
    """A tracker: ``reset`` at the start of each episode, then ``act`` on each observation.

    ``act`` returns ``[linear, angular]`` in [-1, 1] (the env's action space).
    An agent that needs ground truth sets ``privileged = True`` and is called
    as ``act(observation, info)``; it is reported but never ranked.
    An agent that sets ``observes_rgb = True`` also gets ``observation["rgb"]``,
    the first-person (S, S, 3) uint8 view the mask is made from. It is
    rendered in any case, so the episode is otherwise the same, and ranked.
    """

    def reset(self, seed: int | None = None) -> None: ...

    def act(self, observation: dict[str, Any]) -> np.ndarray: ...


@runtime_checkable
class Predictor(Protocol):
    """Stable-Baselines3's predictor protocol (``BaseAlgorithm`` and ``BasePolicy`` both follow it)."""

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False): ...


def is_privileged(agent: Any) -> bool:
    """Whether the agent asked for ``info`` (ground truth); such agents are never ranked."""
    return bool(getattr(agent, "privileged", False))


def act_function(agent: Any) -> Callable[[Any, dict], Any]:
    """The agent's ``act`` as ``(observation, info) -> action``: ``info`` reaches a privileged agent only."""
    if is_privileged(agent):
        return agent.act
    return lambda observation, info: agent.act(observation)


def attach_function(agent: Any) -> Callable[[Any], None] | None:
    """A privileged agent's ``attach(env)``, or None: the runner hands it the episode's env after each reset, before
    the first ``act``, so that it can read the world (the planned oracle reads the map it plans over). Only a
    privileged agent is handed the env; an unprivileged one's ``attach`` is never called."""
    attach = getattr(agent, "attach", None)
    return attach if is_privileged(agent) and callable(attach) else None


def observes_rgb(agent: Any) -> bool:
    """Whether the agent asked for the first-person RGB view beside the mask."""
    return bool(getattr(agent, "observes_rgb", False))
