"""The collected dataset: Minari loads it, masks are byte-exact, episodes replay from their seeds, runs resume."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import minari
import numpy as np
import pytest

from child_processes import AVAILABLE as PROC_AVAILABLE, alive, children
from interrupting import interrupted_on_call
from uc_evt_bench.data.collect import CollectConfig, collect
from uc_evt_bench.data.dataset import collection_config, datasets_root, episode_seeds, replay_masks
from uc_evt_bench.data.episode import collect_episode
from uc_evt_bench.data.records import goal_box, iou_reward

REPO = Path(__file__).resolve().parents[2]


def test_dataset_loads_with_the_recorded_fields(tiny_dataset):
    ds = tiny_dataset
    assert ds.total_steps >= 300 and ds.total_episodes == 5
    assert episode_seeds(ds) == [7 + k for k in range(5)]
    assert ds.storage.metadata["jpeg_encoding"] is False
    assert collection_config(ds)["teacher"]["n_switches"] == 2
    for ep in ds.iterate_episodes():
        t = len(ep.rewards)
        assert ep.observations["mask"].shape == (t + 1, 64, 64, 3) and ep.observations["mask"].dtype == np.uint8
        assert ep.actions.shape == (t, 2) and np.abs(ep.actions).max() <= 1.0
        for key in ("rho", "theta", "goal_rho", "goal_theta", "iou", "target_visible", "random_action"):
            assert len(ep.infos[key]) == t + 1
        goals = np.stack([ep.infos["goal_rho"], ep.infos["goal_theta"]], 1)
        assert (goals[:, 0] > 200).all() and (goals[:, 0] < 600).all() and (np.abs(goals[:, 1]) < 25).all()
        assert len(np.unique(goals, axis=0)) >= 2  # the goal switched within the episode
        boxes = ep.observations["goal_box"]
        np.testing.assert_allclose(boxes, [goal_box(r, th) for r, th in goals], atol=1e-6)
        target = [None if np.isnan(b).any() else tuple(b) for b in ep.infos["target_bbox"]]
        # r_t scores the box after the action against the goal the action was chosen for (equation 4)
        np.testing.assert_allclose(ep.rewards, [iou_reward(tuple(boxes[k]), target[k + 1]) for k in range(t)],
                                   atol=1e-5)


def test_masks_are_byte_exact_and_episodes_replay_from_their_seeds(tiny_dataset, tiny):
    ds, (_, config, env_kwargs) = tiny_dataset, tiny
    env = ds.recover_environment()
    assert env.unwrapped.max_steps == env_kwargs["max_steps"]
    fresh = gym.make(config.env_id, **env_kwargs)
    for ep, seed in zip(ds.iterate_episodes(), episode_seeds(ds)):
        masks = ep.observations["mask"]
        assert np.array_equal(replay_masks(env, seed, ep.actions), masks)  # the recorded actions reproduce it
        if ep.id == 0:  # and storing lost nothing: the same episode run again gives the identical bytes
            again = collect_episode(fresh, seed, config.teacher)
            assert again.observations["mask"].tobytes() == masks.tobytes()
            assert np.array_equal(again.actions, ep.actions)
    env.close()
    fresh.close()


def test_collection_resumes_and_refuses_another_config(tiny_root, tiny, tmp_path):
    dataset_id, config, env_kwargs = tiny
    root = tmp_path / "resumed"
    first = collect(100, 1, dataset_id, root, config, progress=False)
    assert first.total_episodes == 2
    grown = collect(200, 1, dataset_id, root, config, progress=False)
    assert grown.total_episodes == 4 and episode_seeds(grown) == [7, 8, 9, 10]
    with datasets_root(tiny_root):
        reference = minari.load_dataset(dataset_id)
        for ours, theirs in zip(grown.iterate_episodes(), reference.iterate_episodes(range(4))):
            assert np.array_equal(ours.observations["mask"], theirs.observations["mask"])
    with pytest.raises(ValueError, match="collected with"):
        collect(300, 1, dataset_id, root, CollectConfig(env_kwargs=env_kwargs, base_seed=99), progress=False)


def test_parallel_workers_write_the_same_episodes_in_order(tiny_root, tiny, tmp_path):
    dataset_id, config, _ = tiny
    ds = collect(100, 2, dataset_id, tmp_path, config, progress=False)
    with datasets_root(tiny_root):
        reference = minari.load_dataset(dataset_id)
        for ours, theirs in zip(ds.iterate_episodes(), reference.iterate_episodes(range(ds.total_episodes))):
            assert np.array_equal(ours.actions, theirs.actions)
            assert np.array_equal(ours.observations["mask"], theirs.observations["mask"])


def test_a_failure_inside_collection_keeps_its_traceback_rather_than_reading_as_bad_input(tmp_path, monkeypatch):
    from uc_evt_bench.data import collect as collect_module

    def broken(*args, **kwargs):
        raise ValueError("a bug deep in an episode")

    monkeypatch.setattr(collect_module, "collect", broken)
    with pytest.raises(ValueError, match="a bug deep"):  # not SystemExit(2) with "error: ..."
        collect_module.main(["--steps", "10", "--root", str(tmp_path), "--no-progress"])


def test_a_dataset_without_its_collection_settings_is_refused_by_name(tmp_path, tiny_root):
    """A collection killed between creating the dataset and writing its settings leaves one without them."""
    import json
    import shutil

    shutil.copytree(tiny_root, tmp_path / "root")
    meta = tmp_path / "root" / "test" / "flexibleroom" / "tiny-v0" / "data" / "metadata.json"
    kept = {k: v for k, v in json.loads(meta.read_text()).items() if k != "uc_evt_collection"}
    meta.write_text(json.dumps(kept))
    with datasets_root(tmp_path / "root"):
        ds = minari.load_dataset("test/flexibleroom/tiny-v0")
        with pytest.raises(ValueError, match=r"dataset test/flexibleroom/tiny-v0 holds no collection settings "
                                             r"\(uc_evt_collection\): .* delete .*tiny-v0 and collect again"):
            collection_config(ds)


def test_the_command_line_draws_the_targets_speed_up_to_2_m_s_under_the_users_env_kwargs(tmp_path, capsys):
    from uc_evt_bench.data import collect as collect_module

    collect_module.main(["--steps", "40", "--root", str(tmp_path), "--dataset-id", "test/cli/speeds-v0",
                         "--env-kwargs", '{"max_steps": 20}', "--no-progress"])
    with datasets_root(tmp_path):
        ds = minari.load_dataset("test/cli/speeds-v0")
        stored = collection_config(ds)
        assert stored["env_kwargs"] == {"target_speed_mps": [0.5, 2.0], "max_steps": 20}
        env = gym.make(stored["env_id"], **stored["env_kwargs"])
        speeds = [env.reset(seed=s)[1]["target_speed_mps"] for s in episode_seeds(ds)]
    assert len(speeds) == 2 and all(0.5 <= v <= 2.0 for v in speeds)
    assert "test/cli/speeds-v0: 2 episodes, 40 steps" in capsys.readouterr().out


def test_an_interrupt_during_a_write_lets_the_episode_be_written_in_full(tiny_root, tiny, tmp_path, monkeypatch,
                                                                       python_sigint):
    # Ctrl-C lands while the third episode is being appended: it is written whole, then the interrupt goes on.
    from uc_evt_bench.data import dataset as store

    dataset_id, config, _ = tiny
    append_interrupted, _appends = interrupted_on_call(store.append_episodes, 2)
    monkeypatch.setattr(store, "append_episodes", append_interrupted)
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt):
        collect(10_000, 1, dataset_id, tmp_path, config, progress=False)
    assert signal.getsignal(signal.SIGINT) is before
    with datasets_root(tmp_path):
        ds = minari.load_dataset(dataset_id)
    with datasets_root(tiny_root):
        reference = minari.load_dataset(dataset_id)
    assert episode_seeds(ds) == [7, 8, 9]  # created with 7, appended 8, then 9 as the interrupt came
    assert ds.total_steps == sum(len(ep.rewards) for ep in reference.iterate_episodes(range(3)))
    last, = ds.iterate_episodes([2])
    assert np.array_equal(last.actions, next(reference.iterate_episodes([2])).actions)


@pytest.mark.skipif(not PROC_AVAILABLE, reason="finds the pool's workers through /proc")
def test_a_terminated_parallel_collection_stops_its_workers_and_keeps_what_it_wrote(tmp_path):
    # A long run, stopped by SIGTERM once its first episodes are written: the workers must not outlive it.
    args = [sys.executable, "-m", "uc_evt_bench.data.collect", "--steps", "100000", "--workers", "2", "--root",
            str(tmp_path), "--dataset-id", "test/sigterm-v0", "--env-kwargs", '{"max_steps": 60}', "--no-progress"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in [str(REPO), os.environ.get("PYTHONPATH", "")] if p)}
    proc = subprocess.Popen(args, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 90
    data = tmp_path / "test" / "sigterm-v0" / "data"
    while not data.exists() and time.monotonic() < deadline:  # made with the first episode
        time.sleep(0.05)
    time.sleep(0.5)
    workers = children(proc.pid)
    proc.send_signal(signal.SIGTERM)
    _out, err = proc.communicate(timeout=60)
    deadline = time.monotonic() + 10
    while any(alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.returncode == 143, err
    assert "terminated; the episodes written so far are kept in test/sigterm-v0" in err
    assert workers and not [pid for pid in workers if alive(pid)], "workers outlived the terminated collection"
    with datasets_root(tmp_path):
        ds = minari.load_dataset("test/sigterm-v0")
    assert 1 <= ds.total_episodes and ds.total_steps < 100000


def test_a_planned_teacher_dataset_in_the_occluder_room_replays_from_its_seeds(tmp_path):
    from uc_evt_bench.data.episode import TeacherConfig

    config = CollectConfig(env_kwargs={"scene": "flexible_room_occluders", "max_steps": 60}, base_seed=11,
                           teacher=TeacherConfig(n_switches=1, expert="pid-planned"))
    ds = collect(100, 1, "test/occluders/planned-v0", tmp_path, config, progress=False)
    assert collection_config(ds)["teacher"]["expert"] == "pid-planned"
    env = ds.recover_environment()
    assert env.unwrapped.spec_scene.name == "FlexibleRoomOccluders" and env.unwrapped.spec_scene.target_waits_s
    for ep, seed in zip(ds.iterate_episodes(), episode_seeds(ds)):
        assert np.array_equal(replay_masks(env, seed, ep.actions), ep.observations["mask"])
    again = collect_episode(gym.make(config.env_id, **config.env_kwargs), 11, config.teacher)
    assert np.array_equal(again.actions, next(ds.iterate_episodes()).actions)  # the teacher is deterministic too
    env.close()


@pytest.mark.parametrize("argv, message", [
    (["--steps", "0"], "error: steps and workers must be >= 1, got 0, 1"),
    (["--random-prob", "2"], "error: random_prob must be in [0, 1] and max_hold an int >= 1 steps, got 2.0, 4"),
    (["--n-switches", "-1"], "error: n_switches must be an int >= 0, got -1"),
    (["--base-seed", "-1"], "error: base_seed must be an int >= 0 (episode k's seed is base_seed + k), got -1"),
    (["--fixed-goal", "50", "0"], "error: fixed_goal must be (rho* cm, theta* deg) within [200, 600] cm and "
                                  "[-25, 25] deg, the instructions' goals, got (50.0, 0.0)"),
    (["--env-id", "UCEVT-Atlantis-v0"], "error: --env-id UCEVT-Atlantis-v0 with env arguments"),
    (["--env-kwargs", '{"max_steps": 0}'], "max_steps must be an int >= 1 steps, got 0"),
    (["--env-kwargs", "[1]"], "--env-kwargs must be a JSON object, got '[1]'"),
    (["--env-kwargs", '{"obs_sz": 32}'], "error: --env-id UCEVT-FlexibleRoom-v0 with env arguments "
                                         '{"target_speed_mps": [0.5, 2.0], "obs_sz": 32}: the env takes no argument '
                                         "'obs_sz'; it takes scene, obs_size,"),
])
def test_bad_collection_arguments_exit_2_saying_what_was_expected(tmp_path, capsys, argv, message):
    from uc_evt_bench.data import collect as collect_module

    with pytest.raises(SystemExit) as stop:
        collect_module.main(["--steps", "5", *argv, "--root", str(tmp_path), "--no-progress"])
    assert stop.value.code == 2
    assert message in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # no dataset was begun


def test_a_file_as_root_exits_2_saying_a_folder_was_expected(tmp_path, capsys):
    from uc_evt_bench.data import collect as collect_module

    (tmp_path / "datasets").write_text("a file, not the datasets' folder\n")
    with pytest.raises(SystemExit) as stop:
        collect_module.main(["--steps", "5", "--root", str(tmp_path / "datasets"), "--no-progress"])
    assert stop.value.code == 2
    assert capsys.readouterr().err == (f"error: {tmp_path / 'datasets'} is a file; expected the folder that holds "
                                       "the datasets (made if missing)\n")
    assert [p.name for p in tmp_path.iterdir()] == ["datasets"]
