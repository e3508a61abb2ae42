"""Spatial goals (rho*, theta*) and the constants of the paper's protocol (appendix B)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Goal:
    """Where the target should be: horizontal distance [cm] and bearing [deg], negative = left."""

    rho_cm: float
    theta_deg: float


# The four evaluation goals of appendix B.
CLOSE, FAR, LEFT, RIGHT = Goal(200.0, 0.0), Goal(450.0, 0.0), Goal(350.0, -20.0), Goal(350.0, 20.0)
EVALUATION_GOALS = (CLOSE, FAR, LEFT, RIGHT)
RHO_RANGE_CM = (200.0, 600.0)  # goals are kept within these bounds ...
THETA_RANGE_DEG = (-25.0, 25.0)  # ... after a relative change


def shifted(goal: Goal, d_rho_cm: float, d_theta_deg: float) -> Goal:
    """``goal`` moved by a relative instruction, kept within the goal bounds."""
    rho = min(max(goal.rho_cm + d_rho_cm, RHO_RANGE_CM[0]), RHO_RANGE_CM[1])
    theta = min(max(goal.theta_deg + d_theta_deg, THETA_RANGE_DEG[0]), THETA_RANGE_DEG[1])
    return Goal(rho, theta)
