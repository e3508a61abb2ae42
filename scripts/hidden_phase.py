"""Session 47's run-time interventions on what a policy does while its mask shows no target (docs/agap.md, "The
teacher at speed", session 47; diagnostics, not shipped). Agents for the runner:

    AGAP_WEIGHTS=FILE python -m uc_evt_bench.run --agent scripts/hidden_phase.py:NoBackingWhileHidden \\
        --scenes DesertRuins --episodes 50 --seed 7000000
    SEEN_WEIGHTS=A HIDDEN_WEIGHTS=B python -m uc_evt_bench.run --agent scripts/hidden_phase.py:SplitByTarget ...

``NoBackingWhileHidden``: ``hievt`` over ``AGAP_WEIGHTS`` (default the shipped file) whose linear command is held
at 0 or above from step ``AFTER_HIDDEN_STEPS`` + 1 (default 0: from the first) of each spell without the target.
``SplitByTarget``: two ``hievt`` agents on the same observations, both LSTMs kept in step; the action is
``SEEN_WEIGHTS``'s while the mask shows the target and ``HIDDEN_WEIGHTS``'s while it does not. The runner passes
no arguments, so the environment variables stand in for them.
"""

from __future__ import annotations

import os

import numpy as np

from uc_evt_bench.hievt.agent import DEFAULT_WEIGHTS, HIEVTAgent
from uc_evt_bench.world.camera import target_box


def _weights(name: str, given) -> str:
    return str(given if given is not None else os.environ.get(name, DEFAULT_WEIGHTS))


class NoBackingWhileHidden(HIEVTAgent):
    """``hievt`` that does not back away once the target has been out of the mask for ``after_hidden_steps``."""

    def __init__(self, weights=None, after_hidden_steps: int | None = None, **kwargs):
        if after_hidden_steps is None:
            after_hidden_steps = int(os.environ.get("AFTER_HIDDEN_STEPS", "0"))
        if after_hidden_steps < 0:
            raise ValueError(f"after_hidden_steps must be >= 0 (steps of a spell without the target that may still "
                             f"back), got {after_hidden_steps!r}")
        self.after_hidden_steps = after_hidden_steps
        super().__init__(weights=_weights("AGAP_WEIGHTS", weights), **kwargs)

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.hidden_steps = 0

    def act(self, observation) -> np.ndarray:
        action = super().act(observation)  # every step, so the LSTM's state stays in step
        self.hidden_steps = 0 if target_box(observation["mask"]) is not None else self.hidden_steps + 1
        if self.hidden_steps > self.after_hidden_steps and action[0] < 0:
            return np.array([0.0, action[1]], np.float32)
        return action


class SplitByTarget:
    """Two policy files on one observation stream: one acts while the target is in the mask, the other while not."""

    privileged = False

    def __init__(self, seen_weights=None, hidden_weights=None, **kwargs):
        self.seen_agent = HIEVTAgent(weights=_weights("SEEN_WEIGHTS", seen_weights), **kwargs)
        self.hidden_agent = HIEVTAgent(weights=_weights("HIDDEN_WEIGHTS", hidden_weights), **kwargs)

    def reset(self, seed: int | None = None) -> None:
        self.seen_agent.reset(seed)
        self.hidden_agent.reset(seed)

    def act(self, observation) -> np.ndarray:
        seen_action = self.seen_agent.act(observation)
        hidden_action = self.hidden_agent.act(observation)
        return seen_action if target_box(observation["mask"]) is not None else hidden_action

    def close(self) -> None:
        self.seen_agent.close()
        self.hidden_agent.close()
