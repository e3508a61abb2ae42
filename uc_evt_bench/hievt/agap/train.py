"""Train AGAP offline on the teacher dataset: progress bar, periodic evaluation, CSV log, curves, checkpoints.

    python -m uc_evt_bench.hievt.agap.train --run-dir runs/agap --updates 20000

A run directory holds ``log.csv``, ``curves.png``, ``checkpoint.pt`` (everything needed to resume),
``policy.pt`` (the inference policy) and ``policy_<update>.pt`` every ``--snapshot-every`` updates. Running
again with the same ``--run-dir`` resumes from the checkpoint (``--updates`` may grow); the network, algorithm,
dataset (its ids, episodes and steps) and seed must be those of the checkpoint. Ctrl-C or SIGTERM ends a run
between two updates and writes the checkpoint first, so a resumed run goes on exactly as if it had not been
stopped; a hard kill (kill -9, out of memory) loses only the updates since the last checkpoint, which the
resumed run redoes to the same bits and the same log rows.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import os
import sys
import time
from pathlib import Path

import gymnasium as gym
import minari
import numpy as np
import torch
from tqdm import tqdm

import uc_evt_bench  # noqa: F401  (registers the envs)
from uc_evt_bench.atomic_write import save_torch_atomically, write_bytes_atomically
from uc_evt_bench.data.dataset import dataset_exists, datasets_root
from uc_evt_bench.hievt.agap.augment import random_mirror, random_occlusion, random_shift
from uc_evt_bench.hievt.agap.config import AGAPConfig, CQLConfig, TrainConfig
from uc_evt_bench.hievt.agap.cql import CQLSAC
from uc_evt_bench.hievt.agap.evaluate import evaluate
from uc_evt_bench.hievt.agap.plot import plot_curves
from uc_evt_bench.hievt.agap.policy import AGAPPolicy
from uc_evt_bench.hievt.agap.replay import OfflineData
from uc_evt_bench.interrupts import Terminated, exit_code, interrupts_deferred, sigterm_as_interrupt
from uc_evt_bench.refusals import Refused, exit_refused, refuse_a_file_for_a_folder
from uc_evt_bench.runner.results import cpu_kind

CHECKPOINT_FORMAT = "agap-checkpoint-v1"
LOSS_KEYS = ("bellman", "cql", "aux_mse", "actor", "alpha", "q_data", "entropy")
EVAL_KEYS = ("eval_AR", "eval_EL", "eval_SR", "eval_iou")
COLUMNS = ("update", "wall_s", *LOSS_KEYS, *EVAL_KEYS)
MUST_MATCH = ("dataset_id", "seed", "agap", "cql")  # what a resumed run may not change


class TrainingRefused(Refused):
    """The run cannot start as asked (no dataset, a checkpoint of another run, masks of another size),
    reported as bad input (see uc_evt_bench.refusals)."""


def this_machine() -> dict:
    """What a run's numbers hang on beside its config: the same command rounds otherwise on another CPU kind
    (oneDNN, where torch runs the convolutions, picks its kernels by CPU; docs/agap.md, "The shipped weights")."""
    return {"cpu": cpu_kind(), "torch": str(torch.__version__), "mkl_cbwr": os.environ.get("MKL_CBWR"),
            "onednn_max_cpu_isa": os.environ.get("ONEDNN_MAX_CPU_ISA")}


def load_data(cfg: TrainConfig, progress: bool = False) -> OfflineData:
    """The run's dataset, or its datasets' episodes one after the other."""
    with datasets_root(cfg.datasets_root):
        missing = [i for i in cfg.dataset_ids if not dataset_exists(i)]
        if missing:  # Minari's own error offers a download, which this benchmark's datasets never have
            raise TrainingRefused(f"no dataset {', '.join(missing)} in {minari.storage.get_dataset_path()}: make it "
                                  f"with python -m uc_evt_bench.data.collect --dataset-id {missing[0]} --steps N "
                                  "(docs/agap.md), or point --datasets-root at the folder that holds it")
        parts = [OfflineData.from_minari(minari.load_dataset(i), progress=progress, reward=cfg.cql.reward,
                                         memory_input=cfg.agap.memory_input) for i in cfg.dataset_ids]
    try:
        return OfflineData.concatenate(parts)
    except ValueError as e:  # datasets of different mask sizes
        raise TrainingRefused(str(e)) from None


def train(cfg: TrainConfig, data: OfflineData | None = None, progress: bool = True) -> Path:
    """Run (or resume) the training run ``cfg.run_dir`` up to ``cfg.updates`` updates; returns the run dir."""
    run = Path(cfg.run_dir)
    refuse_a_file_for_a_folder(run, "a folder for the run's checkpoint, snapshots and log", f"--run-dir {run}")
    run.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(cfg.threads)
    algo, rng = CQLSAC(cfg.agap, cfg.cql, cfg.seed), np.random.default_rng(cfg.seed)
    done, wall0, machines, resumed = 0, 0.0, [], {}
    if (run / "checkpoint.pt").exists():
        done, wall0, machines, resumed = _resume(run / "checkpoint.pt", cfg, algo, rng)
    here = this_machine()
    if not machines or machines[-1] != here:  # each machine the run trained on, in order
        machines = [*machines, here]
    data = data if data is not None else load_data(cfg, progress)
    if data.grey.shape[-1] != cfg.agap.obs_size:
        raise TrainingRefused(f"the dataset's masks are {data.grey.shape[-1]} px, the network expects "
                              f"{cfg.agap.obs_size}")
    held = _data_size(data)
    if resumed.get("data", held) != held:  # the same id collected on, or another copy: other windows to sample
        raise TrainingRefused(f"{run / 'checkpoint.pt'} was trained on {resumed['data']}, the dataset now holds "
                              f"{held}; use another --run-dir")
    window = cfg.cql.burn_in + cfg.cql.seq_len  # transitions sampled per sequence
    try:
        starts = data.sequence_starts(window)
    except ValueError as e:  # no episode as long as a training window
        raise TrainingRefused(str(e)) from None
    env = gym.make(cfg.eval_env_id, max_steps=cfg.eval_max_steps) if cfg.eval_every else None
    policy = AGAPPolicy(cfg.agap, algo.trunk, algo.actor)
    log = _CSVLog(run / "log.csv", keep_until=done if done else -1)  # a fresh run starts a fresh log
    t0 = time.perf_counter() - wall0
    if done == 0 and cfg.eval_every:
        log.write({"update": 0, "wall_s": 0.0, **evaluate(env, policy.reset, policy.act, cfg.eval_episodes)})
    elif cfg.eval_every and done % cfg.eval_every == 0 and log.lacks_scores(done):
        # an interrupt cut this update's evaluation short; the checkpoint holds the very policy it was evaluating
        log.fill_last(evaluate(env, policy.reset, policy.act, cfg.eval_episodes))
    sums: dict[str, float] = dict(resumed.get("log_sums", {}))  # the losses since the last log row
    bar = tqdm(total=cfg.updates, initial=done, unit="upd", desc="train", disable=not progress, dynamic_ncols=True)
    saved = done  # the update checkpoint.pt holds

    def write_files(u: int, checkpoint: bool, snapshot: bool) -> None:
        policy.training = {"update": u, "config": cfg.to_dict(), "machines": machines}  # how the files were made
        if snapshot:  # first: a run killed between the two resumes past u and would never write it
            save_torch_atomically(run / f"policy_{u}.pt", policy.to_dict())
        if checkpoint:
            _save(run, cfg, algo, rng, policy, u, time.perf_counter() - t0, machines,
                  {"data": held, "log_sums": {k: float(v) for k, v in sums.items()}})

    try:
        for u in range(done + 1, cfg.updates + 1):
            # Ctrl-C or SIGTERM lands between updates, never inside one: the state saved below is update u's whole
            with interrupts_deferred():
                batch = data.sample(rng, starts, cfg.cql.batch_size, window)
                batch = random_occlusion(batch, cfg.cql.occlude_prob, cfg.cql.occlude_steps, rng)
                batch = random_shift(random_mirror(batch, cfg.cql.mirror_prob, rng), cfg.cql.shift_px)
                for k, v in algo.update(batch).items():
                    sums[k] = sums.get(k, 0.0) + v
                done = u
            bar.update()
            evaluating = bool(cfg.eval_every) and u % cfg.eval_every == 0
            wall_s = time.perf_counter() - t0  # before the evaluation, as the losses' time
            scores = evaluate(env, policy.reset, policy.act, cfg.eval_episodes) if evaluating else {}  # may be cut
            with interrupts_deferred():
                if u % cfg.log_every == 0 or evaluating or u == cfg.updates:
                    row = _log_row(log, u, wall_s, sums, scores)
                    bar.set_postfix(bellman=f"{row['bellman']:.3g}", cql=f"{row['cql']:.3g}",
                                    **({"iou": f"{row['eval_iou']:.3f}"} if evaluating else {}))
                saving = u % cfg.checkpoint_every == 0 or u == cfg.updates
                snapshot = bool(cfg.snapshot_every) and u % cfg.snapshot_every == 0
                if saving or snapshot:
                    write_files(u, saving, snapshot)
                saved = u if saving else saved
            if cfg.plot and (evaluating or u == cfg.updates):
                plot_curves(run / "log.csv", run / "curves.png")
    except KeyboardInterrupt:  # keep every finished update: the run resumes from here, as from any checkpoint
        with interrupts_deferred():
            if done > saved:
                if log.last < done:
                    _log_row(log, done, time.perf_counter() - t0, sums, {})
                # the checkpoint, and the snapshot that was due if the interrupt cut the evaluation before it
                due = bool(cfg.snapshot_every) and done % cfg.snapshot_every == 0
                write_files(done, True, due and not (run / f"policy_{done}.pt").exists())
        raise
    finally:
        bar.close()
        if env is not None:
            env.close()
    return run


def _log_row(log: _CSVLog, update: int, wall_s: float, sums: dict[str, float], scores: dict) -> dict:
    """Writes the losses averaged over the updates since the last row (``sums`` is emptied) and any scores."""
    row = {"update": update, "wall_s": wall_s, **{k: v / (update - log.last) for k, v in sums.items()}, **scores}
    log.write(row)
    sums.clear()
    return row


def _data_size(data: OfflineData) -> dict:
    """What a checkpoint records of its dataset, so that a resumed run samples the same windows."""
    return {"episodes": int(len(data.episode_start)), "steps": int(len(data.action))}


def _resume(path: Path, cfg: TrainConfig, algo: CQLSAC, rng: np.random.Generator) -> tuple[int, float, list, dict]:
    ck = torch.load(path, map_location="cpu", weights_only=True)
    if ck.get("format") != CHECKPOINT_FORMAT:
        raise TrainingRefused(f"{path} is not an AGAP checkpoint")
    mine, theirs = cfg.to_dict(), TrainConfig.from_dict(ck["config"]).to_dict()  # fields added since: defaults
    changed = [k for k in MUST_MATCH if mine[k] != theirs[k]]
    if changed:
        raise TrainingRefused(f"{path} was trained with other {', '.join(changed)}: "
                              f"{[theirs[k] for k in changed]}; use another --run-dir")
    algo.load_state_dict(ck["algo"])
    rng.bit_generator.state = ck["rng"]
    torch.set_rng_state(ck["torch_rng"])
    # machines: none before session 20; the dataset's size and the log's running sums: none before session 38
    extra = {k: ck[k] for k in ("data", "log_sums") if k in ck}
    return int(ck["update"]), float(ck["wall_s"]), list(ck.get("machines", [])), extra


def _save(run: Path, cfg: TrainConfig, algo: CQLSAC, rng, policy: AGAPPolicy, update: int, wall_s: float,
          machines: list, extra: dict) -> None:
    weights = policy.to_dict()
    ck = {"format": CHECKPOINT_FORMAT, "config": cfg.to_dict(), "update": update, "wall_s": wall_s,
          "machines": machines, "algo": algo.state_dict(), "rng": rng.bit_generator.state,
          "torch_rng": torch.get_rng_state(), "policy": weights, **extra}
    for name, obj in (("checkpoint.pt", ck), ("policy.pt", weights)):
        save_torch_atomically(run / name, obj)  # a kill mid-write never leaves a broken file


class _CSVLog:
    """Appends rows to log.csv (header once); ``last`` is the update of the last row.

    Rows past ``keep_until`` (logged after the checkpoint a resumed run starts from) are dropped, so a
    resumed log has each update once; the last row's scores are filled in when its evaluation is redone.
    """

    def __init__(self, path: Path, keep_until: int = 0):
        self.path, rows = path, []
        if path.exists():
            with open(path, newline="") as f:
                rows = [r for r in csv.DictReader(f) if int(r["update"]) <= keep_until]
        self.rows = [{c: r.get(c, "") for c in COLUMNS} for r in rows]
        self.last = int(rows[-1]["update"]) if rows else 0
        self._rewrite()

    def lacks_scores(self, update: int) -> bool:
        """Whether the last row is ``update``'s and has no evaluation scores."""
        return self.last == update and all(self.rows[-1][k] == "" for k in EVAL_KEYS)

    def fill_last(self, scores: dict) -> None:
        """Adds ``scores`` to the last row."""
        self.rows[-1].update(scores)
        self._rewrite()

    def _rewrite(self) -> None:
        text = io.StringIO(newline="")
        w = csv.writer(text)
        w.writerow(COLUMNS)
        w.writerows([[r[c] for c in COLUMNS] for r in self.rows])
        write_bytes_atomically(self.path, text.getvalue().encode())  # a kill meanwhile leaves the old log whole

    def write(self, row: dict) -> None:
        cells = ["" if row.get(c) is None else row[c] for c in COLUMNS]
        with open(self.path, "a", newline="") as f:
            csv.writer(f).writerow(cells)
        self.rows.append(dict(zip(COLUMNS, cells)))
        self.last = int(row["update"])


def _add_fields(p: argparse.ArgumentParser, cls, prefix: str = "") -> None:
    for f in dataclasses.fields(cls):
        if f.name in ("agap", "cql"):
            continue
        if f.name == "dataset_id":
            p.add_argument("--dataset-id", nargs="+", default=[f.default], dest="dataset_id",
                           help=f"one Minari dataset id, or several to train on together (default {f.default})")
            continue
        default = f.default
        kind = {bool: _flag, type(None): str}.get(type(default), type(default))
        p.add_argument(f"--{prefix}{f.name.replace('_', '-')}", type=kind, default=default, dest=prefix + f.name,
                       help=f"(default {default})")


def _flag(text: str) -> bool:
    """A true/false option's value; anything else is refused rather than read as False."""
    words = {"1": True, "true": True, "yes": True, "0": False, "false": False, "no": False}
    if text.lower() not in words:
        raise argparse.ArgumentTypeError(f"expected true or false (1/0, yes/no), got {text!r}")
    return words[text.lower()]


def parse_args(argv: list[str] | None = None) -> TrainConfig:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    _add_fields(p, TrainConfig)
    _add_fields(p, CQLConfig)
    _add_fields(p, AGAPConfig)
    a = vars(p.parse_args(argv))
    pick = lambda cls: {f.name: a[f.name] for f in dataclasses.fields(cls) if f.name in a}  # noqa: E731
    return TrainConfig(**{k: v for k, v in pick(TrainConfig).items() if k not in ("agap", "cql")},
                       agap=AGAPConfig(**pick(AGAPConfig)), cql=CQLConfig(**pick(CQLConfig)))


def main(argv: list[str] | None = None) -> None:
    try:
        cfg = parse_args(argv)
    except ValueError as e:  # bad input: what was expected, no traceback
        exit_refused(e)
    try:
        with sigterm_as_interrupt():
            run = train(cfg)
    except Refused as e:  # TrainingRefused, or a file where a folder was expected
        exit_refused(e)
    except KeyboardInterrupt as e:  # Ctrl-C or SIGTERM: every finished update is in the checkpoint
        checkpoint = Path(cfg.run_dir) / "checkpoint.pt"
        kept = (f"updates 1-{torch.load(checkpoint, map_location='cpu', weights_only=True)['update']} are kept in "
                f"{checkpoint}" if checkpoint.exists() else "no update had finished")
        print(f"\n{'terminated' if isinstance(e, Terminated) else 'interrupted'}; {kept}; rerun the same command "
              "to resume.", file=sys.stderr)
        raise SystemExit(exit_code(e)) from None
    print(f"run: {run} (log.csv, curves.png, checkpoint.pt, policy.pt)")


if __name__ == "__main__":
    main()
