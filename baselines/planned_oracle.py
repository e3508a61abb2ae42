"""The privileged planned oracle under its benchmark name ``planned-oracle``: the task, round what blocks the way."""

from __future__ import annotations

from uc_evt_bench.planned_oracle import PlannedAtTaskDistance


class PlannedOracleAgent:
    """``uc_evt_bench.planned_oracle.PlannedAtTaskDistance``: the paper's state PID where a straight walk reaches
    the visible target, else the target's footsteps or a path planned round obstacles, cars and people, at the
    instruction's distance. It reads the world (the runner hands it the env, ``attach``), so it is reported as a
    reference for what the scenes allow, never ranked."""

    privileged = True
    name = "PlannedOracle"

    def __init__(self):
        self._oracle: PlannedAtTaskDistance | None = None
        self._seed: int | None = None
        self._attached = False

    def reset(self, seed: int | None = None) -> None:
        self._seed, self._attached = seed, False

    def attach(self, env) -> None:
        """After each ``env.reset``: plan over this episode's layout (one oracle per env the runner keeps)."""
        if self._oracle is None or self._oracle.env is not env:
            self._oracle = PlannedAtTaskDistance(env)
        self._oracle.reset(self._seed)
        self._attached = True

    def act(self, observation, info):
        if self._oracle is None or not self._attached:
            raise RuntimeError("planned-oracle reads the world: call attach(env) after each env.reset, as the runner "
                               "does (python -m uc_evt_bench.run --agent planned-oracle)")
        return self._oracle.act(observation, info)
