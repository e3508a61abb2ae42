"""A protocol job's episode played step by step, for diagnostics that read the ground truth the agent never sees.

It is the episode the runner scores (the same env, seeds and agent calls, no clock charged), so a diagnostic's
counts belong to the episodes of a results file of that run (tests/test_loss_causes.py checks it).
"""

from __future__ import annotations

from typing import Any, Iterator

import gymnasium as gym
import numpy as np

from uc_evt_bench.agents.protocol import act_function, attach_function
from uc_evt_bench.runner.episode import make_env
from uc_evt_bench.runner.protocols import EpisodeJob


class EpisodeReplay:
    """Iterating yields ``(obs, info, action)`` before each step, then ``(obs, info, None)`` after the last one.

    ``env`` is open while iterating and after, so the world's state can be read at the end; ``close()`` shuts it.
    """

    def __init__(self, agent: Any, job: EpisodeJob):
        self.agent, self.job = agent, job
        self.env: gym.Env = make_env(job)

    def __iter__(self) -> Iterator[tuple[Any, dict, np.ndarray | None]]:
        act = act_function(self.agent)
        self.agent.reset(seed=self.job.seed)
        obs, info = self.env.reset(seed=self.job.seed)
        attach = attach_function(self.agent)
        if attach is not None:
            attach(self.env)
        done = False
        while not done:
            action = act(obs, info)
            yield obs, info, action
            obs, _reward, terminated, truncated, info = self.env.step(action)
            done = terminated or truncated
        yield obs, info, None

    def close(self) -> None:
        self.env.close()
