"""Helpers of the leaderboard tests: tiny real submissions and edits of them (conftest.py makes the fixtures)."""

from __future__ import annotations

import json
from pathlib import Path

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


def edit(path: Path, change, recompute: bool = False) -> None:
    """Apply ``change`` to a JSON file; ``recompute`` refreshes the aggregates as a careful cheat would."""
    doc = json.loads(path.read_text())
    change(doc)
    if recompute:
        doc["aggregates"] = aggregate(doc["episodes"])
    path.write_text(json.dumps(doc))
