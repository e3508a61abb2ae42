"""Where episodes run: in this process, on a local process pool, or on a Ray cluster.

Each worker builds the agent once from its spec (agents need not pickle)
and keeps one env per condition; every episode is reset with its own seed,
so which worker runs an episode does not change its record. Executors yield
records as episodes finish; the caller stores each at once, so a crash
loses only the episodes that were running.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Iterator, Sequence

from uc_evt_bench.agents.protocol import observes_rgb
from uc_evt_bench.refusals import Refused
from uc_evt_bench.runner.episode import AgentError, Clock, make_env, run_episode
from uc_evt_bench.runner.loading import AgentSpec, build
from uc_evt_bench.runner.protocols import EpisodeJob


class WorkerCrashed(RuntimeError):
    """A worker process died (not an exception the agent raised); finished episodes are kept."""


class EpisodeWorker:
    """One agent and its envs; ``run`` plays one job."""

    def __init__(self, agent_spec: AgentSpec, clock: Clock, agent=None):
        self.agent = build(agent_spec) if agent is None else agent
        self.name, self.clock = agent_spec.spec, clock
        self.envs: dict = {}

    def run(self, job: EpisodeJob) -> dict:
        key = (job.condition.env_id, tuple(sorted(job.env_kwargs().items())))
        if key not in self.envs:
            self.envs[key] = make_env(job, rgb=observes_rgb(self.agent))
        return run_episode(self.agent, self.name, self.envs[key], job, self.clock)


def _describe(jobs: Sequence[EpisodeJob]) -> str:
    return ", ".join(f"{j.condition.env_id} [{j.condition.label}] seed {j.seed}" for j in jobs)


def run_serial(jobs: Sequence[EpisodeJob], agent_spec: AgentSpec, clock: Clock, workers: int = 1,
               agent=None) -> Iterator[dict]:
    """In this process, with ``agent`` if given (the runner passes the one it built to describe)."""
    worker = EpisodeWorker(agent_spec, clock, agent)
    for job in jobs:
        yield worker.run(job)


_WORKER: EpisodeWorker | None = None


def _init_process(agent_spec: AgentSpec, clock: Clock) -> None:
    global _WORKER
    _WORKER = EpisodeWorker(agent_spec, clock)


def _run_in_process(job: EpisodeJob) -> dict:
    return _WORKER.run(job)


def run_processes(jobs: Sequence[EpisodeJob], agent_spec: AgentSpec, clock: Clock, workers: int) -> Iterator[dict]:
    # spawn, not fork: a forked copy of a parent holding torch threads or a PyBullet client can deadlock.
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_init_process,
                               initargs=(agent_spec, clock))
    pending = {pool.submit(_run_in_process, job): job for job in jobs}
    finished_cleanly = False
    try:
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            # Hand over the episodes that did finish before reporting a failure among the same batch.
            for future in sorted(finished, key=lambda f: f.exception() is not None):
                job = pending.pop(future)
                try:
                    yield future.result()
                except BrokenProcessPool:
                    running = [job] + [j for f, j in pending.items() if f.running()]
                    raise WorkerCrashed(f"a worker process running agent {agent_spec.spec!r} died (killed, out of "
                                        f"memory or a crash in native code) during one of: {_describe(running)}"
                                        ) from None
        finished_cleanly = True
    finally:
        if not finished_cleanly:
            # Interrupted or failed: stop the episodes still running, or exit would wait for them
            # (their records would be thrown away anyway; the resumed run plays them again).
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
        pool.shutdown(wait=False, cancel_futures=True)


def run_ray(jobs: Sequence[EpisodeJob], agent_spec: AgentSpec, clock: Clock, workers: int) -> Iterator[dict]:
    """Ray actors, one per worker; a cluster when ``RAY_ADDRESS`` is set, else a local Ray instance."""
    try:
        import ray
        from ray.exceptions import RayActorError, RayTaskError
    except ImportError as e:
        raise Refused("--executor ray needs Ray core: pip install 'uc-evt-bench[ray]' (not ray[rllib], which "
                      "pins an old gymnasium)") from e
    address = os.environ.get("RAY_ADDRESS")
    if not ray.is_initialized():
        # A local instance's workers import what this process imports; a cluster's must have the agent installed.
        local_env = {"env_vars": {"PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}}
        ray.init(address=address, num_cpus=None if address else workers, include_dashboard=False,
                 log_to_driver=False, runtime_env=None if address else local_env)
    actor_class = ray.remote(num_cpus=1)(EpisodeWorker)
    actors = [actor_class.remote(agent_spec, clock) for _ in range(max(1, min(workers, len(jobs))))]
    queue, running = list(jobs)[::-1], {}
    for actor in actors:
        if queue:
            job = queue.pop()
            running[actor.run.remote(job)] = (actor, job)
    try:
        while running:
            [ref], _ = ray.wait(list(running), num_returns=1)
            actor, job = running.pop(ref)
            try:
                record = ray.get(ref)
            except RayTaskError as e:
                cause = getattr(e, "cause", None)
                raise (cause if isinstance(cause, Exception) else AgentError(str(e))) from None
            except RayActorError:
                raise WorkerCrashed(f"a Ray worker running agent {agent_spec.spec!r} died during "
                                    f"{_describe([job])}") from None
            if queue:
                nxt = queue.pop()
                running[actor.run.remote(nxt)] = (actor, nxt)
            yield record
    finally:
        for actor in actors:
            ray.kill(actor)


EXECUTORS: dict[str, Callable[..., Iterator[dict]]] = {"process": run_processes, "serial": run_serial, "ray": run_ray}
