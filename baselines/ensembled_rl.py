"""The paper's ensembled-RL baseline (appendix D): four goal-free policies, one per evaluation goal.

Each member has AGAP's network with ``goal_input="none"`` and was trained with the same CQL-SAC on the
noisy teacher's data for its one goal (``collect --fixed-goal``: close 200 cm/0°, far 450/0°, left
350/−20°, right 350/20°). At run time the instruction picks the member: the goal aligner turns the text
into a goal box, the box into (rho*, theta*), and the nearest of the four goals (distances scaled by the
goal ranges, 400 cm and 50°) names the policy. A newly picked member starts from a fresh LSTM state: the
"temporal feature inconsistency during policy switching" the paper blames for this baseline's failures.
The agent reads the mask and the instruction only, never ``info``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from uc_evt_bench.assets import ASSETS
from uc_evt_bench.geometry import bbox_to_polar
from uc_evt_bench.task.goals import CLOSE, FAR, LEFT, RIGHT, RHO_RANGE_CM, THETA_RANGE_DEG, Goal
from uc_evt_bench.world.camera import target_box

MEMBERS = {"close": CLOSE, "far": FAR, "left": LEFT, "right": RIGHT}
DEFAULT_WEIGHTS_DIR = ASSETS / "weights" / "ensembled_rl"
NO_GOAL_BOX = (0.5, 0.5, 0.0, 0.0)  # what a goal-free network is handed; it never reads it


def nearest_member(goal: Goal) -> str:
    """The member whose goal is nearest to ``goal``, distances scaled by the goal ranges; ties go to the first."""
    rho_span = RHO_RANGE_CM[1] - RHO_RANGE_CM[0]
    theta_span = THETA_RANGE_DEG[1] - THETA_RANGE_DEG[0]
    return min(MEMBERS, key=lambda name: ((goal.rho_cm - MEMBERS[name].rho_cm) / rho_span) ** 2
               + ((goal.theta_deg - MEMBERS[name].theta_deg) / theta_span) ** 2)


class EnsembledRL:
    """Instruction → one of four goal-free AGAP policies → action."""

    privileged = False

    def __init__(self, weights_dir: str | Path = DEFAULT_WEIGHTS_DIR, backend: str = "embedded", aligner=None):
        from uc_evt_bench.hievt.agap.policy import load_control_policy  # torch only when an agent is made
        from uc_evt_bench.hievt.aligner import SemanticSpatialGoalAligner

        weights_dir = Path(weights_dir)
        self.members = {}
        for name in MEMBERS:
            policy = load_control_policy(weights_dir / f"{name}.pt")
            if policy.cfg.goal_input != "none":
                raise ValueError(f"{weights_dir / name}.pt takes a goal ({policy.cfg.goal_input!r}); an ensembled-RL "
                                 "member must be trained with --goal-input none")
            self.members[name] = policy
        self.aligner = aligner or SemanticSpatialGoalAligner(backend=backend)
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self._instruction, self._box, self.active = None, None, "far"
        for policy in self.members.values():
            policy.reset()

    def act(self, observation) -> np.ndarray:
        mask, text = observation["mask"], observation["instruction"]
        if text != self._instruction:
            self._instruction = text
            aligned = self.aligner.align(text, self._box if self._box is not None else target_box(mask))
            if aligned.accepted and aligned.bbox is not None:
                self._box = tuple(aligned.bbox)
                picked = nearest_member(Goal(*bbox_to_polar(self._box)))
                if picked != self.active:
                    self.active = picked
                    self.members[picked].reset()
        return self.members[self.active].act(mask, NO_GOAL_BOX)
