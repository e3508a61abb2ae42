"""Per-step traces of replayed episodes, and the goal-switch curve (the paper's figure "tracker_output") from them.

A traces file (``trace_version`` 1, written by ``python -m uc_evt_bench.video --trace``)::

    {"trace_version": 1, "agent": "bbox-pid",
     "episodes": [{"protocol": "main", "env_id": ..., "condition": ..., "seed": ..., "length": ..., "return": ...,
                   "image_size": 64,
                   "switch_steps": [101, ...], "goal_rho": [...], "goal_theta": [...],
                   "target_box": [[cx, cy, w, h] | null, ...]}]}

``agent_kwargs`` (an object) follows ``agent`` when the run was given ``--agent-kwargs``.
``goal_rho``/``goal_theta``/``target_box`` have one entry per step 0..length
(step 0 is the reset). The distance at a step is between the centre of the
target's mask box and that of the goal box ``clip_bbox(polar_to_bbox(rho*, theta*))``,
in pixels of the episode's ``image_size``-pixel observation; NaN while the target is not seen.
"""

from __future__ import annotations

import math

import numpy as np

from uc_evt_bench.geometry import clip_bbox, polar_to_bbox
from uc_evt_bench.leaderboard.schema import RETURN_TOLERANCE, Problem, check_keys
from uc_evt_bench.runner.results import record_id

TRACE_VERSION = 1
TRACE_KEYS = {"trace_version": (int,), "agent": (str,), "episodes": (list,)}
EPISODE_KEYS = {"protocol": (str,), "env_id": (str,), "condition": (str,), "seed": (int,), "length": (int,),
                "return": (int, float), "image_size": (int,), "switch_steps": (list,), "goal_rho": (list,),
                "goal_theta": (list,), "target_box": (list,)}


def centre_distance_px(target_box, goal_rho_cm: float, goal_theta_deg: float, image_size: int) -> float:
    """Pixels between the target box's centre and the goal box's centre; NaN without a target box."""
    if target_box is None:
        return math.nan
    gx, gy, _, _ = clip_bbox(polar_to_bbox(goal_rho_cm, goal_theta_deg))
    return math.hypot(target_box[0] - gx, target_box[1] - gy) * image_size


def distance_series(episode: dict) -> np.ndarray:
    """The centre distance [px] at every step 0..length of a traced episode."""
    return np.array([centre_distance_px(box, rho, theta, episode["image_size"])
                     for box, rho, theta in zip(episode["target_box"], episode["goal_rho"], episode["goal_theta"])])


def switch_windows(episode: dict, before: int, after: int) -> list[np.ndarray]:
    """Distances from ``before`` steps ahead of each switch to ``after`` steps past it, for every whole window."""
    d = distance_series(episode)
    return [d[s - before: s + after + 1] for s in episode["switch_steps"] if s - before >= 0 and s + after < len(d)]


def check_traces(traces, docs: dict[str, dict], where: str) -> list[Problem]:
    """A traces file is well formed and each traced episode is a submitted one, with the same length and return."""
    out = check_keys(traces, TRACE_KEYS, where)
    if out:
        return out
    if traces["trace_version"] != TRACE_VERSION:
        return [Problem(f"{where}: trace_version",
                        f"is {traces['trace_version']}; this verifier reads {TRACE_VERSION}")]
    for k, ep in enumerate(traces["episodes"]):
        at = f"{where}: episodes[{k}]"
        problems = check_keys(ep, EPISODE_KEYS, at)
        if problems:
            out += problems
            continue
        if not len(ep["goal_rho"]) == len(ep["goal_theta"]) == len(ep["target_box"]) == ep["length"] + 1:
            out.append(Problem(at, f"needs length + 1 = {ep['length'] + 1} entries per step column"))
        records = {record_id(r): r for r in docs.get(ep["protocol"], {}).get("episodes", [])}
        record = records.get(record_id(ep))
        if record is None:
            out.append(Problem(at, f"{ep['env_id']} [{ep['condition']}] seed {ep['seed']} is not an episode of the "
                                   f"submitted {ep['protocol']!r} results"))
        elif record["length"] != ep["length"] or abs(record["return"] - ep["return"]) > RETURN_TOLERANCE:
            out.append(Problem(at, f"the trace has length {ep['length']} and return {ep['return']!r}, the record "
                                   f"{record['length']} and {record['return']!r}: it is not the same episode"))
    return out
