"""The data-collection teacher of appendix C: goals drawn in a continuous range, a state PID, random bursts."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uc_evt_bench.oracle import ExitBackingPID, StatePIDOracle
from uc_evt_bench.task.goals import RHO_RANGE_CM, THETA_RANGE_DEG, Goal
from uc_evt_bench.task.schedule import switch_steps


@dataclass(frozen=True)
class GoalSwitch:
    """From ``step`` on, the teacher drives the target to ``goal``."""

    step: int
    goal: Goal


def sample_goal(rng: np.random.Generator) -> Goal:
    """A goal uniform in rho* ∈ (200, 600) cm, theta* ∈ (-25°, 25°) (appendix B, "Goal Randomization")."""
    return Goal(float(rng.uniform(*RHO_RANGE_CM)), float(rng.uniform(*THETA_RANGE_DEG)))


def sample_goal_schedule(rng: np.random.Generator, n_switches: int, max_steps: int,
                         fixed_goal: Goal | None = None) -> list[GoalSwitch]:
    """A first goal at step 0 and ``n_switches`` new ones at the env's switch times (one per even window);
    with ``fixed_goal`` every one is that goal (the single-goal data of an ensembled-RL member, appendix D)."""
    steps = [0] + switch_steps(rng, n_switches, max_steps)
    return [GoalSwitch(step, fixed_goal if fixed_goal is not None else sample_goal(rng)) for step in steps]


def goal_at(schedule: list[GoalSwitch], step: int) -> Goal:
    """The goal in force at ``step``."""
    return [s.goal for s in schedule if s.step <= step][-1]


# The paper's teacher; the PID with a planned chase round what hides the target; the planned oracle at the
# instruction's distance, which goes round whatever blocks the straight way, seen or not; the PID that backs away
# from a target outside the view.
EXPERTS = ("state-pid", "pid-planned", "planned-oracle", "state-pid-exit")


def make_expert(name: str, env=None):
    """The teacher's noise-free policy: ``"state-pid"`` (appendix C, Table 5), ``"pid-planned"``
    (``planned_oracle.PIDUnlessHidden``), ``"planned-oracle"`` (``planned_oracle.PlannedAtTaskDistance``) or
    ``"state-pid-exit"`` (``oracle.ExitBackingPID``), the last three not in the paper; ``"pid-planned"`` and
    ``"planned-oracle"`` read ``env``'s world, so make them after a reset."""
    if name == "state-pid":
        return StatePIDOracle()
    if name == "state-pid-exit":
        return ExitBackingPID()
    if name in ("pid-planned", "planned-oracle"):
        from uc_evt_bench.planned_oracle import PIDUnlessHidden, PlannedAtTaskDistance  # imports the world's planner

        if env is None:
            raise ValueError(f"the {name!r} expert reads the world: pass the env (after its reset)")
        expert = (PIDUnlessHidden if name == "pid-planned" else PlannedAtTaskDistance)(env)
        expert.reset()
        return expert
    raise ValueError(f"expert must be one of {EXPERTS}, got {name!r}")


class NoisyPIDTeacher:
    """The state PID (Table 5 gains) that, with probability ``random_prob`` per step, takes a uniform random
    action and holds it for L ∈ [1, ``max_hold``] steps, L drawn anew for every burst (appendix C).

    ``expert`` replaces the PID by another noise-free policy with ``act(observation, info)`` (``make_expert``);
    it gets the env's ``info`` with the teacher's goal in ``goal_rho`` / ``goal_theta``."""

    def __init__(self, rng: np.random.Generator, random_prob: float = 0.15, max_hold: int = 4, expert=None):
        if not 0.0 <= random_prob <= 1.0 or max_hold < 1:
            raise ValueError(f"random_prob must be in [0, 1] and max_hold >= 1, got {random_prob!r}, {max_hold!r}")
        self.rng, self.random_prob, self.max_hold = rng, random_prob, max_hold
        self.expert = StatePIDOracle() if expert is None else expert
        self._held, self._left = None, 0

    def reset(self) -> None:
        self.expert.reset()
        self._held, self._left = None, 0

    def new_goal(self) -> None:
        """A goal switch: restart the PID so the jump in error gives no derivative kick."""
        getattr(self.expert, "new_goal", self.expert.reset)()

    def act(self, rho_cm: float, theta_deg: float, goal: Goal, info: dict | None = None) -> tuple[np.ndarray, bool]:
        """The action and whether it is a noise action. The expert runs every step so its state stays current."""
        expert_info = {**(info or {}), "rho": rho_cm, "theta": theta_deg, "goal_rho": goal.rho_cm,
                       "goal_theta": goal.theta_deg}
        expert_action = self.expert.act(None, expert_info)
        if self._left == 0 and self.rng.random() < self.random_prob:
            self._held = self.rng.uniform(-1.0, 1.0, 2).astype(np.float32)
            self._left = int(self.rng.integers(1, self.max_hold + 1))
        if self._left > 0:
            self._left -= 1
            return self._held.copy(), True
        return expert_action, False
