"""One registry table for every scene: adding a scene means adding one file to ``envs_assets/scenes``."""

from __future__ import annotations

import json
from dataclasses import dataclass

import gymnasium as gym

from uc_evt_bench.world.scene import SCENES_DIR

ENTRY_POINT = "uc_evt_bench.envs.tracking_env:UCEVTEnv"
MAX_EPISODE_STEPS = 500  # the env's default max_steps: the horizon of every protocol
VERSION = 0


@dataclass(frozen=True)
class SceneEntry:
    """A row of the registry: the gymnasium id, the scene file's stem and the benchmark split."""

    env_id: str
    scene: str
    split: str  # "train" or "unseen"


def _table() -> tuple[SceneEntry, ...]:
    rows = []
    for path in sorted(SCENES_DIR.glob("*.json")):
        spec = json.loads(path.read_text())
        rows.append(SceneEntry(f"UCEVT-{spec['name']}-v{VERSION}", path.stem, spec["split"]))
    return tuple(sorted(rows, key=lambda r: (r.split != "train", r.env_id)))


SCENES = _table()


def env_ids(split: str | None = None) -> list[str]:
    """Registered ids, optionally of one split ("train" or "unseen"), in the board's order: the training scene
    first, then the unseen ones by name."""
    return [row.env_id for row in SCENES if split is None or row.split == split]


def register_all() -> None:
    for row in SCENES:
        if row.env_id not in gym.registry:
            # No TimeLimit: the env keeps its own horizon (max_steps) and says why it ended; gymnasium's
            # wrapper would cut a longer max_steps at 500 without an end_reason.
            gym.register(id=row.env_id, entry_point=ENTRY_POINT, kwargs={"scene": row.scene})
