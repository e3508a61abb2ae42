"""One evaluation run: the protocol's episodes, minus those already in the results file, on an executor."""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from uc_evt_bench.refusals import Refused
from uc_evt_bench.runner.episode import Clock, check_env_arguments
from uc_evt_bench.runner.executors import EXECUTORS, run_serial
from uc_evt_bench.runner.loading import build, describe, resolve
from uc_evt_bench.runner.protocols import EVALUATION_SEED, PROTOCOLS, make_jobs, scene_ids
from uc_evt_bench.runner.results import ResultsFile


@dataclass(frozen=True)
class RunConfig:
    """Everything ``python -m uc_evt_bench.run`` takes; the first seven fields define the agent and the episodes."""

    agent: str  # registered name, module:Class, path/to/file.py:Class or model.zip
    agent_kwargs: tuple[tuple[str, object], ...] = ()  # keyword arguments for the agent's class or function
    protocol: str = "main"  # "main", "speed" or "switches"
    scenes: str = "all"  # "all" or a comma list of env ids / scene names
    episodes: int | None = None  # per condition; None: the protocol's (50)
    seed: int = EVALUATION_SEED  # episode k of each condition has seed ``seed + k``
    env_kwargs: tuple[tuple[str, object], ...] = ()  # extra gym.make arguments for every condition
    clock: Clock = Clock()
    out: Path = Path("results.json")
    workers: int | None = None  # None: all cores
    executor: str = "process"  # "process", "serial" or "ray"
    overwrite: bool = False  # start afresh instead of resuming ``out``
    progress: bool = True


def evaluate(cfg: RunConfig) -> dict:
    """Run what is missing from ``cfg.out`` and return the results document (also on disk)."""
    if cfg.executor not in EXECUTORS:
        raise Refused(f"unknown executor {cfg.executor!r}; choose one of {', '.join(EXECUTORS)}")
    workers = (os.cpu_count() or 1) if cfg.workers is None else cfg.workers
    if not (isinstance(workers, int) and workers >= 1):
        raise Refused(f"--workers must be >= 1, got {cfg.workers!r}")
    jobs = make_jobs(cfg.protocol, cfg.scenes, cfg.episodes, cfg.seed, cfg.env_kwargs)
    check_env_arguments(jobs)
    spec = resolve(cfg.agent, cfg.agent_kwargs)
    agent = build(spec)  # fail here, once, with a clear message, rather than in every worker
    run = {"protocol": cfg.protocol, "scenes": scene_ids(cfg.scenes, PROTOCOLS[cfg.protocol]),
           "episodes": len(jobs) // max(1, len({j.condition for j in jobs})), "seed": cfg.seed,
           "env_kwargs": dict(cfg.env_kwargs), **cfg.clock.as_dict()}
    results = ResultsFile(cfg.out, describe(spec, agent), run, jobs, overwrite=cfg.overwrite)
    todo = [job for job in jobs if job.id not in results.done()]
    serial = cfg.executor == "serial" or (workers == 1 and cfg.executor == "process")
    results.start_session("serial" if serial else cfg.executor, 1 if serial else workers)
    bar = _Bar(len(jobs), len(jobs) - len(todo), cfg.progress)
    started = time.perf_counter()
    try:
        if todo:
            records = (run_serial(todo, spec, cfg.clock, agent=agent) if serial
                       else EXECUTORS[cfg.executor](todo, spec, cfg.clock, min(workers, len(todo))))
            for record in records:
                results.add(record, time.perf_counter() - started)
                bar.update(1)
    finally:
        bar.close()
        results.save()
        results.close()
    return results.document()


class _Bar:
    """tqdm when it is installed and wanted, else nothing."""

    def __init__(self, total: int, initial: int, enabled: bool):
        self.bar = None
        if enabled:
            try:
                from tqdm import tqdm

                self.bar = tqdm(total=total, initial=initial, unit="ep", file=sys.stderr, dynamic_ncols=True)
            except ImportError:
                pass

    def update(self, n: int) -> None:
        if self.bar is not None:
            self.bar.update(n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
