"""Tiny real submissions, made once per session by the runner in this process (2 episodes of 30 steps a condition)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from uc_evt_bench.runner.evaluate import RunConfig, evaluate
from uc_evt_bench.runner.metrics import aggregate
from uc_evt_bench.video import record_episode
from uc_evt_bench.runner.loading import build, resolve
from uc_evt_bench.runner.protocols import make_jobs

REPO = Path(__file__).resolve().parents[2]
SHORT = (("max_steps", 30),)
MAIN_SCENES = "FlexibleRoom,ParkingLot"  # the training scene and one unseen scene


def metadata(name: str, privileged: bool, results: dict, **extra) -> dict:
    return {"metadata_version": 1, "name": name, "authors": ["Test Author"], "link": None,
            "description": f"{name}, a test submission", "privileged": privileged, "model": None,
            "package_version": "0.1.0", "agent": name, "results": results, "partial": True, **extra}


def make_submission(folder: Path, agent: str, protocols=("main", "speed"), traces: bool = False) -> Path:
    folder.mkdir(parents=True)
    results = {}
    for protocol in protocols:
        doc = evaluate(RunConfig(agent=agent, protocol=protocol, scenes=MAIN_SCENES if protocol == "main" else "all",
                                 episodes=2, env_kwargs=SHORT, executor="serial", out=folder / f"{protocol}.json",
                                 progress=False))
        results[protocol] = f"{protocol}.json"
    extra = {}
    if traces:
        spec = resolve(agent)
        job = make_jobs("main", "FlexibleRoom", 1, env_kwargs=SHORT)[0]
        _, trace = record_episode(build(spec), spec.spec, job, "main", [])
        (folder / "traces.json").write_text(json.dumps({"trace_version": 1, "agent": agent, "episodes": [trace]}))
        extra["traces"] = "traces.json"
    (folder / "submission.json").write_text(json.dumps(metadata(agent, doc["agent"]["privileged"], results, **extra),
                                                       indent=1))
    return folder


@pytest.fixture(scope="session")
def board(tmp_path_factory) -> Path:
    """A leaderboard folder with three tiny partial submissions: bbox-pid (with traces), random, state-pid."""
    root = tmp_path_factory.mktemp("board") / "leaderboard"
    make_submission(root / "bbox-pid", "bbox-pid", traces=True)
    make_submission(root / "random", "random", protocols=("main",))
    make_submission(root / "state-pid", "state-pid", protocols=("speed",))
    shutil.copy(REPO / "leaderboard" / "paper_tables.json", root / "paper_tables.json")
    return root


@pytest.fixture
def copy_of(tmp_path):
    """A fresh copy of a submission folder, to tamper with."""
    def _copy(src: Path) -> Path:
        dst = tmp_path / src.name
        shutil.copytree(src, dst)
        return dst
    return _copy


def edit(path: Path, change, recompute: bool = False) -> None:
    """Apply ``change`` to a JSON file; ``recompute`` refreshes the aggregates as a careful cheat would."""
    doc = json.loads(path.read_text())
    change(doc)
    if recompute:
        doc["aggregates"] = aggregate(doc["episodes"])
    path.write_text(json.dumps(doc))
