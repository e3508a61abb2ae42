"""The Minari dataset: created from episode buffers (no DataCollector, so no jax), appended, loaded and replayed.

Storage: Minari's ``parquet`` format with ``jpeg_encoding=False``, so masks are stored as raw uint8 arrays
that parquet compresses losslessly (a mask is a few flat colours: 0.30 KB a step over session 16's 1.75 M steps,
against 12 KB raw; a few hundred steps take about twice that a step).
"""

from __future__ import annotations

import copy
import json
import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable

import gymnasium as gym
import minari
import numpy as np
from minari.data_collector import EpisodeBuffer

from uc_evt_bench.data.records import observation_space
from uc_evt_bench.refusals import Refused, refuse_a_file_for_a_folder

DATA_FORMAT = "parquet"
CONFIG_KEY = "uc_evt_collection"  # dataset metadata key holding the collection config as JSON


@contextmanager
def datasets_root(root: str | Path | None):
    """Point Minari at ``root`` (its ``MINARI_DATASETS_PATH``) for the duration; None keeps Minari's default."""
    if root is None:
        yield
        return
    refuse_a_file_for_a_folder(root, "the folder that holds the datasets")  # before Minari fails making its folders
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(Path(root).resolve())
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


def dataset_exists(dataset_id: str) -> bool:
    return dataset_id in minari.list_local_datasets()


def create_dataset(dataset_id: str, env_id: str, env_kwargs: dict, obs_size: int, config: dict,
                   first: list[EpisodeBuffer]) -> minari.MinariDataset:
    """A new dataset holding the episodes ``first`` (Minari needs at least one to create a dataset)."""
    spec = copy.deepcopy(gym.spec(env_id))
    spec.kwargs = {**spec.kwargs, **env_kwargs}  # recover_environment() then rebuilds the env that collected
    ds = minari.create_dataset_from_buffers(
        dataset_id, first, env=spec, eval_env=spec, algorithm_name="noisy-state-pid (HIEVT appendix C)",
        author="uc-evt-bench", author_email="uc-evt-bench@users.noreply.invalid",
        code_permalink="uc_evt_bench/data/collect.py",
        observation_space=observation_space(obs_size), action_space=gym.spaces.Box(-1.0, 1.0, (2,), np.float32),
        description="UC-EVT teacher data: state PID with random-action bursts, goals uniform in "
                    "rho* in (200, 600) cm, theta* in (-25, 25) deg, switched within episodes; reward = "
                    "IoU(goal box, target box) (HIEVT eq. 4).",
        data_format=DATA_FORMAT, jpeg_encoding=False)
    ds.storage.update_metadata({CONFIG_KEY: json.dumps(config, sort_keys=True)})
    return ds


class CollectionRefused(Refused):
    """A collection that cannot go on as asked (bad settings, a dataset collected otherwise or left without its
    settings), reported as bad input (see uc_evt_bench.refusals)."""


def collection_config(ds: minari.MinariDataset) -> dict:
    """The settings the dataset was collected with, which a resumed collection must repeat."""
    if CONFIG_KEY not in ds.storage.metadata:  # created, then killed before its settings were written
        raise CollectionRefused(f"dataset {ds.spec.dataset_id} holds no collection settings ({CONFIG_KEY}): it was "
                                f"not written by uc_evt_bench.data.collect, or a collection was killed as it began; "
                                f"delete {Path(ds.spec.data_path).parent} and collect again")
    return json.loads(ds.storage.metadata[CONFIG_KEY])


def append_episodes(ds: minari.MinariDataset, buffers: Iterable[EpisodeBuffer]) -> None:
    """Add episodes whose ``id`` continues the dataset's numbering (a re-written id overwrites a partial one)."""
    ds.storage.update_episodes(list(buffers))
    ds.episode_indices = np.arange(ds.storage.total_episodes)


def episode_seeds(ds: minari.MinariDataset) -> list[int]:
    return [int(m["seed"]) for m in ds.storage.get_episode_metadata(range(ds.storage.total_episodes))]


def replay_masks(env: gym.Env, seed: int, actions: np.ndarray) -> np.ndarray:
    """The masks an env reset with ``seed`` shows under ``actions``: the recorded ones, if the record is sound."""
    obs, _ = env.reset(seed=int(seed))
    masks = [obs["mask"].copy()]
    for action in actions:
        obs, *_ = env.step(np.asarray(action, dtype=np.float32))
        masks.append(obs["mask"].copy())
    return np.stack(masks)
