"""The paper's metrics as pure functions over episode records, with percentile-bootstrap intervals.

- AR: mean accumulated reward (the record's ``return``);
- EL: mean episode length in steps;
- SR: fraction of episodes that reach the horizon (``length >= max_steps``,
  500 in the paper, "the percentage of episodes reaching 500 steps"), so an
  episode lost or collided on its very last step counts as reaching it. Every
  episode counts: short ones are never dropped.
"""

from __future__ import annotations

from typing import Callable, Iterable, Mapping, Sequence

import numpy as np

from uc_evt_bench.runner.protocols import DEFAULT_CONDITION

BOOTSTRAP_RESAMPLES = 2000
CONFIDENCE = 0.95
BOOTSTRAP_SEED = 0  # the intervals are part of the results file, so they must not change between runs


def returns(records: Sequence[Mapping]) -> np.ndarray:
    return np.array([float(r["return"]) for r in records], dtype=np.float64)


def lengths(records: Sequence[Mapping]) -> np.ndarray:
    return np.array([float(r["length"]) for r in records], dtype=np.float64)


def successes(records: Sequence[Mapping]) -> np.ndarray:
    """1.0 for each episode that reached its horizon, else 0.0."""
    return np.array([float(r["length"] >= r["max_steps"]) for r in records], dtype=np.float64)


def accumulated_reward(records: Sequence[Mapping]) -> float:
    """AR: the mean return."""
    return float(returns(records).mean())


def episode_length(records: Sequence[Mapping]) -> float:
    """EL: the mean length in steps."""
    return float(lengths(records).mean())


def success_rate(records: Sequence[Mapping]) -> float:
    """SR: the fraction of episodes that reached the horizon."""
    return float(successes(records).mean())


def bootstrap_ci(values: Iterable[float], confidence: float = CONFIDENCE, resamples: int = BOOTSTRAP_RESAMPLES,
                 seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """Percentile-bootstrap interval of the mean: resample the episodes with replacement ``resamples`` times."""
    x = np.asarray(list(values), dtype=np.float64)
    if x.size == 0:
        raise ValueError("a confidence interval needs at least one episode")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(resamples, x.size))].mean(axis=1)
    tail = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(means, [tail, 1.0 - tail])
    return (float(lo), float(hi))


METRICS: dict[str, tuple[Callable, Callable]] = {  # name -> (point estimate, per-episode values)
    "AR": (accumulated_reward, returns),
    "EL": (episode_length, lengths),
    "SR": (success_rate, successes),
}


def condition_key(record: Mapping) -> str:
    """The aggregate key of a record: its env id, plus ``[condition]`` unless it is the default condition."""
    cond = record.get("condition", DEFAULT_CONDITION)
    return record["env_id"] if cond == DEFAULT_CONDITION else f"{record['env_id']}[{cond}]"


def summarise(records: Sequence[Mapping]) -> dict:
    """AR, EL, SR of one group of episodes, each with its ``<name>_ci`` interval, and the count ``n``."""
    out: dict = {"n": len(records)}
    for name, (point, values) in METRICS.items():
        out[name] = point(records)
        out[f"{name}_ci"] = list(bootstrap_ci(values(records)))
    return out


def aggregate(records: Sequence[Mapping]) -> dict[str, dict]:
    """Aggregates keyed by :func:`condition_key`, in the order the conditions first appear."""
    groups: dict[str, list] = {}
    for r in records:
        groups.setdefault(condition_key(r), []).append(r)
    return {key: {"env_id": rows[0]["env_id"], "condition": rows[0].get("condition", DEFAULT_CONDITION),
                  **summarise(rows)} for key, rows in groups.items()}
