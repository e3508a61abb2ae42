"""Session 43's test-time mirror of ``hievt``'s policy, tried and not shipped (docs/agap.md, "A left-right
mirror"). An agent for the runner:

    python -m uc_evt_bench.run --agent scripts/mirror_policy.py:MirrorAveraged --scenes FlexibleRoom \\
        --episodes 20 --seed 7000000

``MirrorAveraged`` is ``hievt`` whose policy is made left-right symmetric: a second copy of the policy watches
the mirrored stream (each mask's columns reversed, the goal box at 1 - cx; its own LSTM state and last-seen
plane), and the action is the mean of the two, the mirrored copy's turn negated. So the agent answers a mirrored
world with the mirrored action, to the last bit, whatever the weights learnt; it costs a second policy step.
"""

from __future__ import annotations

import numpy as np

from uc_evt_bench.hievt.agap.policy import load_control_policy
from uc_evt_bench.hievt.agent import DEFAULT_WEIGHTS, HIEVTAgent


class MirrorAveragedPolicy:
    """Two copies of one policy, one on the stream as seen and one on its mirror; ``act`` averages them."""

    def __init__(self, direct, mirrored):
        if direct is mirrored:  # one LSTM state and last-seen plane cannot follow both streams
            raise ValueError("the mirrored stream needs its own copy of the policy, not the same object")
        self.direct, self.mirrored = direct, mirrored

    @classmethod
    def load(cls, weights) -> "MirrorAveragedPolicy":
        return cls(load_control_policy(weights), load_control_policy(weights))

    def reset(self) -> None:
        self.direct.reset()
        self.mirrored.reset()

    def act(self, mask: np.ndarray, goal_box) -> np.ndarray:
        seen = np.array(self.direct.act(mask, goal_box), np.float32)  # copies: a policy may reuse its buffer
        cx, cy, w, h = goal_box
        mirror = np.array(self.mirrored.act(np.ascontiguousarray(mask[:, ::-1]), (1.0 - cx, cy, w, h)), np.float32)
        # forward: the mean; turn: the mean of the seen turn and the mirrored copy's turn negated, written as one
        # difference so that the mirrored world's action is this one's with its turn negated bit for bit
        return np.array([(seen[0] + mirror[0]) / 2, (seen[1] - mirror[1]) / 2], np.float32)


class MirrorAveraged(HIEVTAgent):
    """``hievt`` with :class:`MirrorAveragedPolicy` over its own weights."""

    def __init__(self, weights=DEFAULT_WEIGHTS, **kwargs):
        super().__init__(weights=weights, **kwargs)
        self.policy = MirrorAveragedPolicy(self.policy, load_control_policy(weights))  # hievt's own as the direct
        self.reset()
