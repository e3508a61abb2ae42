"""Instruction schedules: the first instruction and N switches at random steps (appendix B)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uc_evt_bench.task.goals import Goal
from uc_evt_bench.task.instructions import Instruction


@dataclass(frozen=True)
class ScheduledInstruction:
    """An instruction that appears at ``step`` and the goal in force from then on."""

    step: int
    instruction: Instruction
    goal: Goal


def switch_steps(rng: np.random.Generator, n_switches: int, episode_steps: int) -> list[int]:
    """N switch steps, one in each of N evenly spaced windows, so switches never bunch up; strictly increasing
    within [1, episode_steps) for any N < episode_steps."""
    span = episode_steps / (n_switches + 1)
    jitter = span / 3
    steps = [int(round(span * (k + 1) + rng.uniform(-jitter, jitter))) for k in range(n_switches)]
    # Windows under 3 steps wide can round two switches onto one step (the env fires one switch a step). Pushing
    # a step one past its predecessor changes nothing where windows are wider, and stays below episode_steps:
    # the last window's step is at most episode_steps - 2 span / 3 + 0.5, and span >= 1.
    for k in range(1, n_switches):
        steps[k] = max(steps[k], steps[k - 1] + 1)
    return steps


def make_schedule(rng: np.random.Generator, instructions: tuple[Instruction, ...], n_switches: int,
                  relative_share: float, episode_steps: int) -> list[ScheduledInstruction]:
    """The episode's instructions in order; the first at step 0.

    Absolute switches visit the table's absolute goals without replacement
    (four switches over the paper's four goals visit each once), never
    repeating the goal in force; a switch is relative with probability
    ``relative_share`` when some relative instruction changes the goal.
    """
    by_goal: dict[Goal, list[Instruction]] = {}
    for ins in instructions:
        if ins.kind == "absolute":
            by_goal.setdefault(Goal(ins.rho_cm, ins.theta_deg), []).append(ins)
    relative = [ins for ins in instructions if ins.kind == "relative"]
    if not by_goal:
        raise ValueError("the instruction table needs at least one absolute instruction to start an episode")
    goals = list(by_goal)
    pick = lambda rows: rows[int(rng.integers(len(rows)))]  # noqa: E731

    first = goals[int(rng.integers(len(goals)))]
    schedule = [ScheduledInstruction(0, pick(by_goal[first]), first)]
    queue: list[Goal] = []
    for step in switch_steps(rng, n_switches, episode_steps):
        current = schedule[-1].goal
        changing = [ins for ins in relative if ins.apply(current) != current]
        if changing and rng.random() < relative_share:
            ins = pick(changing)
            schedule.append(ScheduledInstruction(step, ins, ins.apply(current)))
            continue
        if len(goals) == 1:
            raise ValueError("switching between absolute goals needs at least two distinct goals in the table")
        if not [g for g in queue if g != current]:
            queue += [goals[k] for k in rng.permutation(len(goals))]
        goal = next(g for g in queue if g != current)
        queue.remove(goal)
        schedule.append(ScheduledInstruction(step, pick(by_goal[goal]), goal))
    return schedule
