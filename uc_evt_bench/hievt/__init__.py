"""HIEVT's Semantic-Spatial Goal Aligner: user instruction -> target attributes + spatial goal box.

Importing this package loads no model; ``SemanticSpatialGoalAligner`` and
``GoalService`` are imported on first access.
"""

from __future__ import annotations

__all__ = ["AlignedGoal", "AlignerConfig", "GoalService", "SemanticSpatialGoalAligner"]


def __getattr__(name: str):
    if name in ("SemanticSpatialGoalAligner", "AlignerConfig"):
        from uc_evt_bench.hievt import aligner

        return getattr(aligner, name)
    if name == "AlignedGoal":
        from uc_evt_bench.hievt.goal import AlignedGoal

        return AlignedGoal
    if name == "GoalService":
        from uc_evt_bench.hievt.service import GoalService

        return GoalService
    raise AttributeError(f"module 'uc_evt_bench.hievt' has no attribute {name!r}")
