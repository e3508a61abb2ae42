"""Collect the offline dataset with the noisy state-PID teacher, in parallel processes, resumably.

    python -m uc_evt_bench.data.collect --steps 300000 --workers 2

Episode ``k`` is reset with seed ``base_seed + k`` and is written to the Minari dataset as episode ``k``, in
order, as soon as it and all before it are done; a second run with the same arguments continues where the
first stopped (the dataset's episode count says where) and stops once the dataset holds ``--steps`` steps.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

import gymnasium as gym
import minari
from tqdm import tqdm

from uc_evt_bench.data import DEFAULT_DATASET_ID
from uc_evt_bench.data import dataset as store
from uc_evt_bench.data.episode import TeacherConfig, collect_episode
from uc_evt_bench.data.teacher import EXPERTS
from uc_evt_bench.envs.arguments import check_env
from uc_evt_bench.interrupts import Terminated, exit_code, interrupts_deferred, sigterm_as_interrupt
from uc_evt_bench.refusals import Refused, exit_refused

# The target's speed is drawn per episode up to the speed protocol's fastest, 2.0 m/s: a policy trained at the
# env's default 0.5-1.0 m/s never sees a target outrun the tracker and kept SR 0.18 at 2.0 m/s (docs/agap.md).
TRAIN_ENV_KWARGS = {"target_speed_mps": [0.5, 2.0]}


@dataclass(frozen=True)
class CollectConfig:
    """What a dataset is made of; two runs resume each other only if these agree."""

    env_id: str = "UCEVT-FlexibleRoom-v0"  # a train scene; its randomisation is on by default
    env_kwargs: dict = field(default_factory=lambda: dict(TRAIN_ENV_KWARGS))  # env arguments (e.g. {"obs_size": 64})
    base_seed: int = 0  # episode k is reset with seed base_seed + k
    teacher: TeacherConfig = TeacherConfig()

    def __post_init__(self):
        if not (isinstance(self.base_seed, int) and self.base_seed >= 0):
            raise ValueError("base_seed must be an int >= 0 (episode k's seed is base_seed + k), "
                             f"got {self.base_seed!r}")

    def check_env(self) -> None:
        """Make and reset the env once here, so that a bad env id or argument is one clear ``ValueError`` before
        any worker starts."""
        try:
            check_env(self.env_id, self.env_kwargs, self.base_seed)
        except ValueError as e:
            raise ValueError(f"--env-id {self.env_id} with env arguments {json.dumps(self.env_kwargs)}: {e}") from None


_worker_env: gym.Env | None = None


def _init_worker(env_id: str, env_kwargs: dict) -> None:
    import uc_evt_bench  # noqa: F401  (registers the envs in a spawned process)

    global _worker_env
    _worker_env = gym.make(env_id, **env_kwargs)


def _work(seed: int, episode_id: int, teacher: TeacherConfig):
    return collect_episode(_worker_env, seed, teacher, episode_id=episode_id)


def collect(steps: int, workers: int = 1, dataset_id: str = DEFAULT_DATASET_ID, root: str | Path | None = None,
            config: CollectConfig = CollectConfig(), progress: bool = True) -> minari.MinariDataset:
    """Grow (or create) the dataset until it holds at least ``steps`` steps; returns it."""
    if steps < 1 or workers < 1:
        raise store.CollectionRefused(f"steps and workers must be >= 1, got {steps!r}, {workers!r}")
    try:
        config.check_env()
    except ValueError as e:  # an env id or argument the env refuses
        raise store.CollectionRefused(str(e)) from None
    wanted = json.loads(json.dumps(asdict(config)))
    with store.datasets_root(root):
        ds = minari.load_dataset(dataset_id) if store.dataset_exists(dataset_id) else None
        if ds is not None and _with_defaults(store.collection_config(ds)) != wanted:
            raise store.CollectionRefused(f"dataset {dataset_id!r} was collected with {store.collection_config(ds)}, "
                                          f"not {wanted}: choose another --dataset-id")
        done_steps = 0 if ds is None else ds.storage.total_steps
        next_id = 0 if ds is None else ds.storage.total_episodes
        bar = tqdm(total=steps, initial=min(done_steps, steps), unit="step", desc="collect", disable=not progress,
                   dynamic_ncols=True)
        for buffer in _episodes(config, next_id, workers, lambda: done_steps < steps):
            with interrupts_deferred():  # Minari rewrites metadata.json in place: an interrupt there would empty it
                if ds is None:
                    obs_size = int(config.env_kwargs.get("obs_size", 64))
                    ds = store.create_dataset(dataset_id, config.env_id, config.env_kwargs, obs_size, wanted,
                                              [buffer])
                else:
                    store.append_episodes(ds, [buffer])
            done_steps += len(buffer)
            bar.update(min(len(buffer), max(0, steps - bar.n)))
        bar.close()
        return minari.load_dataset(dataset_id)


def _with_defaults(stored: dict) -> dict:
    """A stored collection config with the fields added since it was written at their defaults."""
    teacher = {**asdict(TeacherConfig()), **stored.get("teacher", {})}
    return json.loads(json.dumps({**asdict(CollectConfig()), **stored, "teacher": teacher}))


def _episodes(config: CollectConfig, first_id: int, workers: int, more):
    """Episode buffers in id order from ``first_id`` while ``more()``; ``workers`` processes run ahead."""
    if workers == 1:
        _init_worker(config.env_id, config.env_kwargs)
        k = first_id
        while more():
            yield _work(config.base_seed + k, k, config.teacher)
            k += 1
        return
    ctx = multiprocessing.get_context("spawn")  # PyBullet clients are not fork-safe
    with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker,
                             initargs=(config.env_id, config.env_kwargs)) as pool:
        pending: dict[int, Future] = {}
        k = first_id
        while more():
            while len(pending) < 2 * workers:  # keep every worker busy while the main process writes
                nxt = k + len(pending)
                pending[nxt] = pool.submit(_work, config.base_seed + nxt, nxt, config.teacher)
            yield pending.pop(k).result()
            k += 1
        for f in pending.values():
            f.cancel()


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, required=True, help="stop once the dataset holds this many steps")
    p.add_argument("--workers", type=int, default=1, help="parallel collection processes")
    p.add_argument("--dataset-id", default=DEFAULT_DATASET_ID, help="Minari dataset id")
    p.add_argument("--root", default=None,
                   help="Minari datasets folder (default: $MINARI_DATASETS_PATH or ~/.minari/datasets)")
    p.add_argument("--env-id", default=CollectConfig.env_id)
    p.add_argument("--env-kwargs", default="{}",
                   help=f'JSON over the defaults {json.dumps(TRAIN_ENV_KWARGS)}, e.g. \'{{"obs_size": 96}}\'')
    p.add_argument("--base-seed", type=int, default=0)
    p.add_argument("--random-prob", type=float, default=TeacherConfig.random_prob)
    p.add_argument("--max-hold", type=int, default=TeacherConfig.max_hold)
    p.add_argument("--n-switches", type=int, default=TeacherConfig.n_switches)
    p.add_argument("--fixed-goal", type=float, nargs=2, metavar=("RHO_CM", "THETA_DEG"), default=None,
                   help="one goal for every step (an ensembled-RL member's data, appendix D), e.g. 200 0")
    p.add_argument("--expert", choices=EXPERTS, default=TeacherConfig.expert,
                   help="the teacher's noise-free policy: the paper's state PID; the PID with a planned chase "
                        "round whatever hides the target; the planned oracle at the instruction's distance, which "
                        "goes round whatever blocks the straight way; or the PID that backs away turning at full "
                        "rate while the target is outside the view (the last three not in the paper)")
    p.add_argument("--no-progress", action="store_true")
    a = p.parse_args(argv)
    fixed = None if a.fixed_goal is None else (a.fixed_goal[0], a.fixed_goal[1])
    try:
        extra = json.loads(a.env_kwargs)
        if not isinstance(extra, dict):
            raise ValueError("not an object")
    except ValueError as e:  # json's errors are ValueErrors
        p.error(f"--env-kwargs must be a JSON object, got {a.env_kwargs!r}: {e}")
    try:
        config = CollectConfig(a.env_id, {**TRAIN_ENV_KWARGS, **extra}, a.base_seed,
                               TeacherConfig(a.random_prob, a.max_hold, a.n_switches, fixed, a.expert))
    except ValueError as e:  # bad input: what was expected, no traceback
        exit_refused(e)
    try:
        with sigterm_as_interrupt():
            ds = collect(a.steps, a.workers, a.dataset_id, a.root, config, progress=not a.no_progress)
    except Refused as e:  # any other error is a failure: its traceback stays
        exit_refused(e)
    except KeyboardInterrupt as e:  # Ctrl-C or SIGTERM: the pool is shut down, the episodes written are kept
        print(f"\n{'terminated' if isinstance(e, Terminated) else 'interrupted'}; the episodes written so far are "
              f"kept in {a.dataset_id}; rerun the same command to resume.", file=sys.stderr)
        raise SystemExit(exit_code(e)) from None
    print(f"{a.dataset_id}: {ds.total_episodes} episodes, {ds.total_steps} steps, "
          f"{ds.storage.metadata.get('dataset_size')} MB at {ds.storage.data_path}")


if __name__ == "__main__":
    main()
