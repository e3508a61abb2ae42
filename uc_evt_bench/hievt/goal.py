"""Spatial goals: what the aligner returns, the goal range, and the deterministic reasoner.

A parsed instruction sets each polar component (distance rho, bearing theta)
to an absolute value, moves it by an increment, keeps it, or leaves it
unspecified. The reasoner turns that into a goal box through the project's
camera geometry, so every box it produces is one a real person can make.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from uc_evt_bench.geometry import Box, bbox_to_polar, polar_to_bbox

ZERO_DELTA: Box = (0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class GoalRange:
    """The goal space the policy is trained on (paper, appendix 'Goal Randomization')."""

    rho_min_cm: float = 200.0  # closest goal distance [cm]
    rho_max_cm: float = 600.0  # farthest goal distance [cm]
    theta_max_deg: float = 25.0  # largest goal bearing either side [deg]
    close_cm: float = 200.0  # g_close distance [cm]
    far_cm: float = 450.0  # g_far distance [cm]
    neutral_cm: float = 350.0  # distance of g_left / g_right, used when only a side is named [cm]
    side_deg: float = 20.0  # bearing of g_left / g_right [deg]
    step_cm: float = 150.0  # one relative distance step, Table 4 [cm]
    step_deg: float = 20.0  # one relative bearing step, Table 4 [deg]

    def clamp(self, rho_cm: float, theta_deg: float) -> tuple[float, float]:
        """(rho, theta) moved into the goal space."""
        rho = min(max(rho_cm, self.rho_min_cm), self.rho_max_cm)
        theta = min(max(theta_deg, -self.theta_max_deg), self.theta_max_deg)
        return rho, theta


@dataclass(frozen=True)
class Component:
    """What an instruction says about one polar component."""

    mode: Literal["absolute", "relative", "keep"]
    value: float = 0.0  # absolute value, or increment for 'relative' [cm or deg]


@dataclass(frozen=True)
class SpatialMeaning:
    """The spatial content of an instruction; None means the instruction does not say."""

    rho: Component | None = None
    theta: Component | None = None

    @property
    def empty(self) -> bool:
        """True when the instruction says nothing about where the target should be."""
        return self.rho is None and self.theta is None

    @property
    def is_relative(self) -> bool:
        """True when some component depends on where the target is now."""
        return any(c is not None and c.mode != "absolute" for c in (self.rho, self.theta))


@dataclass(frozen=True)
class AlignedGoal:
    """The aligner's answer: target semantics and the goal box G*."""

    category: str  # target category, e.g. "person"
    attributes: tuple[str, ...]  # e.g. ("red", "tall")
    bbox: Box | None  # goal box G* (cx, cy, w, h), normalised; the kept goal when rejected
    delta: Box  # increment dG = G* - G applied to the current box
    source: str  # which stage decided: "parser", "llm", "retrieval", "rejected"
    latency_s: float  # wall time of this alignment [s]
    reason: str = ""  # why the goal was kept or corrected; empty when nothing to say
    accepted: bool = True  # False: no new goal, the current one stays
    notes: tuple[str, ...] = field(default=())  # trace of the stages, for logs


def neutral_box(goal_range: GoalRange = GoalRange()) -> Box:
    """The box relative instructions start from when no box is known: (neutral distance, 0 deg)."""
    return polar_to_bbox(goal_range.neutral_cm, 0.0)


def resolve(meaning: SpatialMeaning, current: tuple[float, float] | None, goal_range: GoalRange) -> tuple[float, float]:
    """The goal (rho_cm, theta_deg) that ``meaning`` asks for, given the current (rho, theta).

    Unspecified components keep their current value when the instruction is
    relative (Table 4: "move closer" keeps the bearing), and take the neutral
    goal when it is purely absolute (Table 4: "keep the person on the left" is
    (350 cm, -20 deg) wherever the person is now).
    """
    ref_rho, ref_theta = current if current is not None else (goal_range.neutral_cm, 0.0)
    pure_absolute = not meaning.is_relative
    defaults = (goal_range.neutral_cm, 0.0) if pure_absolute else (ref_rho, ref_theta)
    out = []
    for comp, ref, default in ((meaning.rho, ref_rho, defaults[0]), (meaning.theta, ref_theta, defaults[1])):
        if comp is None:
            out.append(default)
        elif comp.mode == "absolute":
            out.append(comp.value)
        elif comp.mode == "keep":
            out.append(ref)
        else:
            out.append(ref + comp.value)
    return goal_range.clamp(out[0], out[1])


def goal_from_meaning(meaning: SpatialMeaning, current_bbox: Box | None, goal_range: GoalRange) -> tuple[Box, Box]:
    """(G*, dG) for ``meaning`` applied to ``current_bbox`` (None: the target is not seen)."""
    base = current_bbox if current_bbox is not None else neutral_box(goal_range)
    current = bbox_to_polar(base) if current_bbox is not None else None
    goal = polar_to_bbox(*resolve(meaning, current, goal_range))
    return goal, box_delta(goal, base)


def box_delta(goal: Box, base: Box) -> Box:
    """Component-wise goal - base."""
    return tuple(g - b for g, b in zip(goal, base))  # type: ignore[return-value]


def apply_delta(base: Box, delta: Box) -> Box:
    """base + delta, refused when the result is not a box (non-finite or non-positive size)."""
    out = tuple(b + d for b, d in zip(base, delta))
    if not all(math.isfinite(v) for v in out) or out[2] <= 0 or out[3] <= 0:
        raise ValueError(f"increment {delta!r} on {base!r} gives no valid box: {out!r}")
    return out  # type: ignore[return-value]
