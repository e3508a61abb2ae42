"""A tiny teacher dataset (a few hundred steps in short episodes), made once per test session in a temp folder."""

from __future__ import annotations

import minari
import pytest

from uc_evt_bench.data.collect import CollectConfig, collect
from uc_evt_bench.data.dataset import datasets_root
from uc_evt_bench.data.episode import TeacherConfig

TINY_ENV_KWARGS = {"max_steps": 60}  # 60-step episodes: five of them make the 300-step dataset
TINY_CONFIG = CollectConfig(env_kwargs=TINY_ENV_KWARGS, base_seed=7, teacher=TeacherConfig(n_switches=2))
TINY_ID = "test/flexibleroom/tiny-v0"


@pytest.fixture(scope="session")
def tiny_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("minari")
    collect(300, workers=1, dataset_id=TINY_ID, root=root, config=TINY_CONFIG, progress=False)
    return root


@pytest.fixture
def tiny():
    """The tiny dataset's id, collection config and env arguments."""
    return TINY_ID, TINY_CONFIG, TINY_ENV_KWARGS


@pytest.fixture
def tiny_dataset(tiny_root):
    with datasets_root(tiny_root):
        yield minari.load_dataset(TINY_ID)
