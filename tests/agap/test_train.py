"""Tiny training runs on the tiny dataset: logs, curves, checkpoints, exact resume, save → load → same actions."""

import csv
import dataclasses
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from interrupting import interrupted_on_call
from uc_evt_bench.data.collect import CollectConfig, collect
from uc_evt_bench.hievt.agap.config import AGAPConfig, CQLConfig, TrainConfig
from uc_evt_bench.hievt.agap.cql import CQLSAC
from uc_evt_bench.hievt.agap.policy import AGAPPolicy, load_policy
from uc_evt_bench.hievt.agap.replay import OfflineData
from uc_evt_bench.hievt.agap.train import LOSS_KEYS, TrainingRefused, load_data, parse_args, this_machine, train
from uc_evt_bench.runner.results import cpu_kind

REPO = Path(__file__).resolve().parents[2]
SMALL = CQLConfig(batch_size=4, seq_len=8, cql_n_actions=3, lr=1e-3)


@pytest.fixture(scope="module")
def data(tiny_root):
    from uc_evt_bench.data.dataset import datasets_root
    import minari

    with datasets_root(tiny_root):
        return OfflineData.from_minari(minari.load_dataset("test/flexibleroom/tiny-v0"))


def _cfg(tmp_path, name, **kw):
    base = dict(dataset_id="test/flexibleroom/tiny-v0", run_dir=str(tmp_path / name), updates=4, log_every=2,
                eval_every=0, checkpoint_every=2, plot=False, cql=SMALL)
    return TrainConfig(**{**base, **kw})


def _assert_same_networks(run_a, run_b):
    """The two runs' checkpoints hold bit-identical networks."""
    a = torch.load(run_a / "checkpoint.pt", weights_only=True)["algo"]
    b = torch.load(run_b / "checkpoint.pt", weights_only=True)["algo"]
    for name in ("trunk", "actor", "critic", "critic_target"):
        for key in a[name]:
            assert torch.equal(a[name][key], b[name][key]), (name, key)


def test_sequences_stay_inside_episodes(data):
    starts = data.sequence_starts(8)
    batch = data.sample(np.random.default_rng(0), starts, 64, 8)
    assert batch.grey.shape == (64, 9, 64, 64) and batch.action.shape == (64, 8, 2) and batch.iou.shape == (64, 9)
    ends = data.episode_start + data.episode_steps  # index of each episode's last observation
    for s in starts:
        e = np.searchsorted(data.episode_start, s, side="right") - 1
        assert data.episode_start[e] <= s and s + 8 <= ends[e]


def test_a_tiny_run_logs_evaluates_plots_and_checkpoints(tmp_path, data):
    cfg = _cfg(tmp_path, "run", updates=6, log_every=4, eval_every=6, eval_episodes=1, eval_max_steps=15,
               checkpoint_every=3, snapshot_every=4, plot=True)
    run = train(cfg, data=data, progress=False)
    assert sorted(p.name for p in run.glob("policy_*.pt")) == ["policy_4.pt"]  # every 4th update, kept
    assert load_policy(run / "policy_4.pt").cfg == cfg.agap
    # each policy file says how it was made: its update, the run's settings and the machine it trained on
    assert load_policy(run / "policy_4.pt").training == {"update": 4, "config": cfg.to_dict(),
                                                          "machines": [this_machine()]}
    assert this_machine()["cpu"] == cpu_kind() and this_machine()["torch"] == str(torch.__version__)
    assert load_policy(run / "policy.pt").training["update"] == 6
    assert load_policy(run / "policy.pt").training["config"]["cql"]["shift_px"] == cfg.cql.shift_px
    with open(run / "log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["update"]) for r in rows] == [0, 4, 6]
    assert all(math.isfinite(float(r["bellman"])) and math.isfinite(float(r["cql"])) for r in rows[1:])
    assert [r["eval_iou"] != "" for r in rows] == [True, False, True]
    assert float(rows[0]["eval_EL"]) == 15.0
    assert (run / "curves.png").stat().st_size > 1000
    ck = torch.load(run / "checkpoint.pt", weights_only=True)
    assert ck["update"] == 6 and ck["config"]["cql"]["batch_size"] == 4


def test_resume_continues_exactly_and_refuses_another_config(tmp_path, data):
    straight = train(_cfg(tmp_path, "straight", updates=4), data=data, progress=False)
    train(_cfg(tmp_path, "resumed", updates=2), data=data, progress=False)
    with open(tmp_path / "resumed" / "log.csv", "a") as f:  # a row logged after the checkpoint, then killed
        f.write("3" + "," * 12 + "\n")
    resumed = train(_cfg(tmp_path, "resumed", updates=4), data=data, progress=False)
    _assert_same_networks(straight, resumed)
    with open(resumed / "log.csv", newline="") as f:
        assert [int(r["update"]) for r in csv.DictReader(f)] == [2, 4]
    assert torch.load(resumed / "checkpoint.pt", weights_only=True)["machines"] == [this_machine()]  # one machine
    with pytest.raises(ValueError, match="cql"):
        train(_cfg(tmp_path, "resumed", updates=6, cql=CQLConfig(batch_size=8, seq_len=8)), data=data, progress=False)


def test_a_run_resumed_on_another_cpu_lists_both_machines(tmp_path, data, monkeypatch):
    import uc_evt_bench.hievt.agap.train as train_module

    train(_cfg(tmp_path, "moved", updates=2), data=data, progress=False)
    here = this_machine()
    monkeypatch.setattr(train_module, "this_machine", lambda: {**here, "cpu": "Other CPU, avx2"})
    run = train(_cfg(tmp_path, "moved", updates=4), data=data, progress=False)
    assert load_policy(run / "policy.pt").training["machines"] == [here, {**here, "cpu": "Other CPU, avx2"}]


def test_save_load_gives_identical_actions(tmp_path, data):
    algo = CQLSAC(AGAPConfig(), SMALL, seed=3)
    batch = data.sample(np.random.default_rng(0), data.sequence_starts(8), 4, 8)
    algo.update(batch)
    policy = AGAPPolicy(AGAPConfig(), algo.trunk, algo.actor)
    policy.save(tmp_path / "policy.pt")
    loaded = load_policy(tmp_path / "policy.pt")  # torch.load(weights_only=True) inside
    masks = np.repeat(data.grey[:12, :, :, None], 3, axis=-1)  # grey → any 3-channel mask with the same grey
    for p in (policy, loaded):
        p.reset()
    for k in range(12):  # the LSTM state is carried: 12 steps in a row must agree, not only the first
        assert np.array_equal(policy.act(masks[k], data.goal_box[k]), loaded.act(masks[k], data.goal_box[k]))


def test_cli_flags_fill_the_configs():
    cfg = parse_args(["--updates", "7", "--lr", "1e-4", "--lstm-dim", "32", "--learn-alpha", "false",
                      "--datasets-root", "/tmp/x"])
    assert cfg.updates == 7 and cfg.cql.lr == 1e-4 and cfg.agap.lstm_dim == 32 and cfg.cql.learn_alpha is False
    assert cfg.datasets_root == "/tmp/x" and cfg.cql.batch_size == 128 and cfg.cql.seq_len == 20
    assert TrainConfig.from_dict(cfg.to_dict()) == cfg


def test_a_half_precision_file_is_half_the_size_and_acts_like_its_rounded_weights(tmp_path, data):
    from uc_evt_bench.hievt.agap.compact import main as compact

    algo = CQLSAC(AGAPConfig(), SMALL, seed=3)
    policy = AGAPPolicy(AGAPConfig(), algo.trunk, algo.actor, training={"update": 7, "config": {"seed": 3}})
    policy.save(tmp_path / "full.pt")
    compact([str(tmp_path / "full.pt"), str(tmp_path / "half.pt")])
    full, half = (tmp_path / "full.pt").stat().st_size, (tmp_path / "half.pt").stat().st_size
    assert 0.49 < half / full < 0.51  # 2 bytes a weight instead of 4, the same small header
    loaded = load_policy(tmp_path / "half.pt")
    w = loaded.trunk.state_dict()["aligner.cnn.0.weight"]
    assert w.dtype == torch.float32  # widened on load: inference runs in float32 as before
    assert torch.equal(w, policy.trunk.state_dict()["aligner.cnn.0.weight"].half().float())
    assert loaded.training == {"update": 7, "config": {"seed": 3}}  # the compacted file keeps how it was made
    masks = np.repeat(data.grey[:12, :, :, None], 3, axis=-1)
    for p in (policy, loaded):
        p.reset()
    diffs = [np.abs(policy.act(masks[k], data.goal_box[k]) - loaded.act(masks[k], data.goal_box[k])).max()
             for k in range(12)]
    assert 0 < max(diffs) < 1e-2  # a different policy, but only by the rounding of its weights


def test_burn_in_splits_off_the_first_observations(data):
    starts = data.sequence_starts(8 + 3)
    batch = data.sample(np.random.default_rng(1), starts, 5, 8 + 3)
    head, rest = batch.split_burn_in(3)
    grey, goal_box = head.grey, head.goal_box
    assert grey.shape == (5, 3, 64, 64) and goal_box.shape == (5, 3, 4) and head.seen_box.shape == (5, 3, 4)
    assert head.action.shape == (5, 0, 2)  # the burn-in's observations carry no transitions
    assert torch.equal(rest.seen_weight, batch.seen_weight[:, 3:])
    assert rest.grey.shape == (5, 9, 64, 64) and rest.action.shape == (5, 8, 2) and rest.iou.shape == (5, 9)
    # the sequence starts at the window's 4th observation, with its transition
    assert torch.equal(rest.grey[:, 0], batch.grey[:, 3]) and torch.equal(rest.action[:, 0], batch.action[:, 3])
    assert torch.equal(grey, batch.grey[:, :3]) and torch.equal(rest.reward, batch.reward[:, 3:])
    with pytest.raises(ValueError, match="more transitions"):
        batch.split_burn_in(11)


def test_burn_in_observations_set_the_state_the_losses_see(data):
    cql = CQLConfig(batch_size=4, seq_len=8, cql_n_actions=3, lr=1e-3, burn_in=3)
    batch = data.sample(np.random.default_rng(2), data.sequence_starts(11), 4, 11)
    other = dataclasses.replace(batch, grey=batch.grey.clone())
    other.grey[:, :3] = 0  # other burn-in frames, the same sequence after them
    first, second = CQLSAC(AGAPConfig(), cql, seed=5), CQLSAC(AGAPConfig(), cql, seed=5)
    torch.manual_seed(0)
    a = first.update(batch)
    torch.manual_seed(0)
    b = second.update(other)
    assert a["q_data"] != b["q_data"]  # the critics read an LSTM state that the burn-in frames left
    plain = CQLSAC(AGAPConfig(), SMALL, seed=5)  # the same nets without a burn-in: a zero state
    torch.manual_seed(0)
    c = plain.update(batch.split_burn_in(3)[1])
    assert c["q_data"] not in (a["q_data"], b["q_data"])
    with pytest.raises(ValueError, match="seq_len \\+ burn_in = 11"):
        first.update(batch.split_burn_in(3)[1])


def test_a_run_with_burn_in_samples_longer_windows(tmp_path, data):
    cql = CQLConfig(batch_size=4, seq_len=8, cql_n_actions=3, lr=1e-3, burn_in=4)
    run = train(_cfg(tmp_path, "burn", updates=2, cql=cql), data=data, progress=False)
    assert load_policy(run / "policy.pt").training["config"]["cql"]["burn_in"] == 4
    assert parse_args(["--burn-in", "4"]).cql.burn_in == 4
    with pytest.raises(ValueError, match="burn_in"):
        CQLConfig(burn_in=-1)


def _bellman_losses(tmp_path, data, name, **augment):
    """Two updates of the small recipe with ``augment``'s settings: each update's Bellman loss, and the policy."""
    cql = dataclasses.replace(SMALL, **augment)
    run = train(_cfg(tmp_path, name, updates=2, log_every=1, cql=cql), data=data, progress=False)
    with open(run / "log.csv", newline="") as f:
        return [float(r["bellman"]) for r in csv.DictReader(f)], load_policy(run / "policy.pt")


def test_a_run_with_occlusion_learns_from_occluded_batches(tmp_path, data):
    plain, _ = _bellman_losses(tmp_path, data, "plain", occlude_prob=0.0, occlude_steps=6)
    occluded, policy = _bellman_losses(tmp_path, data, "occluded", occlude_prob=1.0, occlude_steps=6)
    assert plain[0] != occluded[0]  # the same seed's first batch, every sequence occluded
    assert policy.training["config"]["cql"]["occlude_prob"] == 1.0
    cfg = parse_args(["--occlude-prob", "0.3", "--occlude-steps", "12"]).cql
    assert (cfg.occlude_prob, cfg.occlude_steps) == (0.3, 12)


def test_a_run_with_the_mirror_learns_from_mirrored_batches(tmp_path, data):
    plain, _ = _bellman_losses(tmp_path, data, "plain", mirror_prob=0.0)
    mirrored, policy = _bellman_losses(tmp_path, data, "mirrored", mirror_prob=1.0)
    assert plain[0] != mirrored[0]  # the same seed's first batch, every sequence mirrored
    assert policy.training["config"]["cql"]["mirror_prob"] == 1.0
    assert parse_args(["--mirror-prob", "0.5"]).cql.mirror_prob == 0.5


def _episodes(steps: list[int], first_action: float) -> OfflineData:
    """A hand-made dataset: one episode per entry of ``steps``; action rows count up from ``first_action``."""
    rows = sum(t + 1 for t in steps)
    starts = np.cumsum([0] + [t + 1 for t in steps[:-1]])
    action = np.stack([first_action + np.arange(rows, dtype=np.float32)] * 2, axis=1)
    return OfflineData(np.zeros((rows, 64, 64), np.uint8), np.zeros((rows, 4), np.float32),
                       np.zeros(rows, np.float32), action, np.zeros(rows, np.float32), np.zeros(rows, bool),
                       starts, np.asarray(steps))


def test_several_datasets_are_concatenated_episode_by_episode():
    a, b = _episodes([3, 2], first_action=0.0), _episodes([4], first_action=100.0)  # 7 rows, then 5
    both = OfflineData.concatenate([a, b])
    assert list(both.episode_start) == [0, 4, 7] and list(both.episode_steps) == [3, 2, 4]
    assert both.total_steps == 9 and len(both.action) == 12
    # windows of 2 transitions: episode 0 starts at 0, 1; episode 1 at 4; b's episode at 7, 8, 9
    assert list(both.sequence_starts(2)) == [0, 1, 4, 7, 8, 9]
    batch = both.sample(np.random.default_rng(0), np.array([7]), 1, 2)
    assert batch.action[0, :, 0].tolist() == [100.0, 101.0]  # b's first rows, unchanged
    assert OfflineData.concatenate([a]) is a
    with pytest.raises(ValueError, match="at least one"):
        OfflineData.concatenate([])


def test_a_run_trains_on_several_datasets_and_records_them(tmp_path, tiny_root):
    ids = ("test/flexibleroom/tiny-v0", "test/flexibleroom/second-v0")
    collect(30, workers=1, dataset_id=ids[1], root=tmp_path, config=CollectConfig(env_kwargs={"max_steps": 30}),
            progress=False)
    shutil.copytree(tiny_root, tmp_path, dirs_exist_ok=True)  # both datasets under one root
    cfg = _cfg(tmp_path, "both", dataset_id=list(ids), datasets_root=str(tmp_path), updates=2)
    assert cfg.dataset_id == ids and cfg.dataset_ids == ids
    data = load_data(cfg)
    assert data.total_steps == 300 + 30 and len(data.episode_steps) == 5 + 1
    run = train(cfg, progress=False)
    assert load_policy(run / "policy.pt").training["config"]["dataset_id"] == ids
    with pytest.raises(ValueError, match="dataset_id"):  # resuming on one of the two is another run
        train(_cfg(tmp_path, "both", dataset_id=ids[0], datasets_root=str(tmp_path), updates=4), progress=False)


def test_a_count_given_as_true_is_refused():
    with pytest.raises(ValueError, match="updates must be an int >= 1, got True"):
        TrainConfig(updates=True)


def test_the_occlusion_augmentation_refuses_the_turned_memory_plane_it_would_misdraw():
    with pytest.raises(ValueError, match="occlude_prob > 0 needs memory_input 'none' or 'last-seen'"):
        TrainConfig(agap=AGAPConfig(memory_input="last-seen-turned"), cql=CQLConfig(occlude_prob=0.3))
    TrainConfig(agap=AGAPConfig(memory_input="last-seen"), cql=CQLConfig(occlude_prob=0.3))  # the one it draws


def test_dataset_ids_are_checked_and_one_stays_a_string():
    assert parse_args(["--dataset-id", "a/b-v0"]).dataset_id == "a/b-v0"
    assert parse_args(["--dataset-id", "a/b-v0", "c/d-v0"]).dataset_id == ("a/b-v0", "c/d-v0")
    assert TrainConfig(dataset_id=["a/b-v0"]).dataset_id == "a/b-v0"
    with pytest.raises(ValueError, match="twice"):
        TrainConfig(dataset_id=("a/b-v0", "a/b-v0"))
    with pytest.raises(ValueError, match="Minari dataset id"):
        TrainConfig(dataset_id=())


def test_ctrl_c_inside_an_update_keeps_it_and_the_resumed_run_goes_on_exactly(tmp_path, data, monkeypatch,
                                                                             python_sigint):
    # Ctrl-C lands in the middle of update 3 of a run that checkpoints every 4: update 3 finishes, is logged and
    # saved, and a run resumed from there ends where a run never stopped does.
    straight = train(_cfg(tmp_path, "straight", updates=6, checkpoint_every=4, snapshot_every=3), data=data,
                     progress=False)
    real_update = CQLSAC.update
    update_interrupted, calls = interrupted_on_call(real_update, 3)
    monkeypatch.setattr(CQLSAC, "update", update_interrupted)
    cfg = _cfg(tmp_path, "stopped", updates=6, checkpoint_every=4, snapshot_every=3)
    with pytest.raises(KeyboardInterrupt):
        train(cfg, data=data, progress=False)
    monkeypatch.setattr(CQLSAC, "update", real_update)
    run = tmp_path / "stopped"
    assert len(calls) == 3 and torch.load(run / "checkpoint.pt", weights_only=True)["update"] == 3
    assert load_policy(run / "policy_3.pt").training["update"] == 3  # the snapshot due at 3 was written
    with open(run / "log.csv", newline="") as f:
        assert [int(r["update"]) for r in csv.DictReader(f)] == [2, 3]  # the losses of update 3 are logged
    train(cfg, data=data, progress=False)
    _assert_same_networks(straight, run)
    with open(run / "log.csv", newline="") as f:
        assert [int(r["update"]) for r in csv.DictReader(f)] == [2, 3, 4, 6]


def test_an_evaluation_cut_by_ctrl_c_is_redone_when_the_run_resumes(tmp_path, data, monkeypatch, python_sigint):
    import uc_evt_bench.hievt.agap.train as trainer

    kw = dict(updates=4, eval_every=2, eval_episodes=1, eval_max_steps=5, checkpoint_every=4)
    straight = train(_cfg(tmp_path, "straight", **kw), data=data, progress=False)
    real_evaluate = trainer.evaluate
    evaluate_interrupted, calls = interrupted_on_call(real_evaluate, 2)  # 1: update 0's, 2: update 2's
    monkeypatch.setattr(trainer, "evaluate", evaluate_interrupted)
    with pytest.raises(KeyboardInterrupt):
        train(_cfg(tmp_path, "stopped", **kw), data=data, progress=False)
    monkeypatch.setattr(trainer, "evaluate", real_evaluate)
    run = tmp_path / "stopped"
    with open(run / "log.csv", newline="") as f:
        assert [(r["update"], r["eval_iou"] != "") for r in csv.DictReader(f)] == [("0", True), ("2", False)]
    train(_cfg(tmp_path, "stopped", **kw), data=data, progress=False)
    _assert_same_networks(straight, run)
    with open(straight / "log.csv", newline="") as f, open(run / "log.csv", newline="") as g:
        rows, resumed = list(csv.DictReader(f)), list(csv.DictReader(g))
    assert [r["update"] for r in resumed] == ["0", "2", "4"]
    for key in ("eval_AR", "eval_EL", "eval_SR", "eval_iou", *LOSS_KEYS):  # update 2's scores are there again
        assert [r[key] for r in resumed] == [r[key] for r in rows], key


class HardKill(Exception):
    """Stands for a kill -9 or an out-of-memory end: no handler of the trainer's runs."""


def test_a_run_killed_hard_resumes_to_the_same_log_and_snapshots(tmp_path, data, monkeypatch):
    # Rows every 3 updates, checkpoints every 2, a snapshot at 4: killed inside update 5, the checkpoint holds
    # update 4, whose loss the next row (6) must still average in (before session 38 it was lost: a third too low).
    kw = dict(updates=6, log_every=3, checkpoint_every=2, snapshot_every=4)
    straight = train(_cfg(tmp_path, "straight", **kw), data=data, progress=False)
    real_update, calls = CQLSAC.update, []

    def killed_in_update_5(algo, batch):
        calls.append(1)
        if len(calls) == 5:
            raise HardKill
        return real_update(algo, batch)

    monkeypatch.setattr(CQLSAC, "update", killed_in_update_5)
    with pytest.raises(HardKill):
        train(_cfg(tmp_path, "killed", **kw), data=data, progress=False)
    monkeypatch.setattr(CQLSAC, "update", real_update)
    run = tmp_path / "killed"
    assert torch.load(run / "checkpoint.pt", weights_only=True)["update"] == 4 and (run / "policy_4.pt").exists()
    train(_cfg(tmp_path, "killed", **kw), data=data, progress=False)
    _assert_same_networks(straight, run)
    with open(straight / "log.csv", newline="") as f, open(run / "log.csv", newline="") as g:
        rows, resumed = list(csv.DictReader(f)), list(csv.DictReader(g))
    assert [int(r["update"]) for r in resumed] == [3, 6]
    for key in LOSS_KEYS:  # row 6 is the mean of updates 4, 5 and 6 in both
        assert [r[key] for r in resumed] == [r[key] for r in rows], key


def test_a_run_resumed_on_a_changed_dataset_is_refused(tmp_path, data):
    train(_cfg(tmp_path, "run", updates=2), data=data, progress=False)
    grown = OfflineData.concatenate([data, data])  # as if the same id had been collected on
    with pytest.raises(TrainingRefused, match=r"was trained on \{'episodes': (\d+), 'steps': (\d+)\}, the dataset "
                                              r"now holds \{'episodes': "):
        train(_cfg(tmp_path, "run", updates=4), data=grown, progress=False)


def test_a_terminated_training_command_says_what_it_kept_and_exits_143(tmp_path, tiny_root):
    args = [sys.executable, "-m", "uc_evt_bench.hievt.train", "--datasets-root", str(tiny_root), "--dataset-id",
            "test/flexibleroom/tiny-v0", "--run-dir", str(tmp_path / "run"), "--updates", "100000", "--batch-size",
            "4", "--seq-len", "8", "--cql-n-actions", "3", "--eval-every", "0", "--checkpoint-every", "100000",
            "--log-every", "1", "--plot", "false"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in [str(REPO), os.environ.get("PYTHONPATH", "")] if p)}
    proc = subprocess.Popen(args, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log, deadline = tmp_path / "run" / "log.csv", time.monotonic() + 120
    while (not log.exists() or log.read_text().count("\n") < 3) and time.monotonic() < deadline:
        time.sleep(0.05)  # the header and two updates' rows
    proc.send_signal(signal.SIGTERM)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    update = torch.load(tmp_path / "run" / "checkpoint.pt", weights_only=True)["update"]
    assert update >= 2 and f"terminated; updates 1-{update} are kept in {tmp_path / 'run' / 'checkpoint.pt'}" in err
    with open(log, newline="") as f:
        assert int(list(csv.DictReader(f))[-1]["update"]) == update


def test_a_failure_inside_training_keeps_its_traceback_rather_than_reading_as_bad_input(tmp_path, monkeypatch):
    from uc_evt_bench.hievt.agap import train as train_module

    def diverged(cfg):  # e.g. a policy gone to NaN, refused by the evaluation env
        raise ValueError("action must be 2 finite numbers")

    monkeypatch.setattr(train_module, "train", diverged)
    with pytest.raises(ValueError, match="finite"):  # not SystemExit(2) with "error: ..."
        train_module.main(["--run-dir", str(tmp_path / "run")])


@pytest.mark.parametrize("argv, message", [
    (["--updates", "0"], "error: updates must be an int >= 1, got 0"),
    (["--eval-every", "-1"], "error: eval_every must be an int >= 0, got -1"),
    (["--checkpoint-every", "0"], "error: checkpoint_every must be an int >= 1, got 0"),
    (["--dataset-id", "nowhere/none-v0"], "error: no dataset nowhere/none-v0 in "),
    (["--learn-alpha", "on"], "argument --learn-alpha: expected true or false (1/0, yes/no), got 'on'"),
])
def test_bad_training_arguments_exit_2_saying_what_was_expected(tmp_path, capsys, argv, message):
    from uc_evt_bench.hievt.agap.train import main

    with pytest.raises(SystemExit) as stop:
        main(["--run-dir", str(tmp_path / "run"), "--datasets-root", str(tmp_path), *argv])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and message in err
    if "no dataset" in message:  # and says how to make it, since none can be downloaded
        assert f"in {tmp_path}: make it with python -m uc_evt_bench.data.collect --dataset-id nowhere/none-v0" in err


@pytest.mark.parametrize("flag, message", [
    ("--run-dir", "error: --run-dir {file} is a file; expected a folder for the run's checkpoint, snapshots and log "
                  "(made if missing)\n"),
    ("--datasets-root", "error: {file} is a file; expected the folder that holds the datasets (made if missing)\n"),
])
def test_a_file_where_a_folder_is_expected_exits_2_and_is_left_as_it_was(tmp_path, capsys, flag, message):
    from uc_evt_bench.hievt.agap.train import main

    file = tmp_path / "notes.txt"
    file.write_text("a file, not a folder\n")
    folders = {"--run-dir": str(tmp_path / "run"), "--datasets-root": str(tmp_path), flag: str(file)}
    with pytest.raises(SystemExit) as stop:
        main([arg for pair in folders.items() for arg in pair] + ["--updates", "1"])
    assert stop.value.code == 2
    assert capsys.readouterr().err == message.format(file=file)
    assert file.read_text() == "a file, not a folder\n"
