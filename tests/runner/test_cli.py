"""The CLI end to end: an agent by path, determinism, resume after an interrupt, crashes, real-time mode."""

import signal
import subprocess
import sys
import time

import pytest

from agent_files import TURNER_FILE
from child_processes import AVAILABLE as PROC_AVAILABLE, alive, children
from cli_support import SHORT, cli_env, load, run_cli
from uc_evt_bench.runner.episode import Clock
from uc_evt_bench.runner.evaluate import RunConfig, evaluate
from uc_evt_bench.runner.results import SCHEMA_VERSION, deterministic_view

CRASHING = '''
import os
import numpy as np

class Crashes:
    def reset(self, seed=None):
        self.seed, self.calls = seed, 0

    def act(self, observation):
        self.calls += 1
        if os.environ.get("CRASH_MODE") == "nan" and self.seed == 1000001 and self.calls == 4:
            return [float("nan"), 0.0]
        if os.environ.get("CRASH_MODE") == "raise" and self.seed == 1000002:
            raise RuntimeError("my tracker broke")
        if os.environ.get("CRASH_MODE") == "exit" and self.seed == 1000004:
            os._exit(3)  # a worker dying outright, as in a segfault
        return np.array([0.2, 0.0], dtype=np.float32)
'''


def test_agent_file_by_path_writes_the_public_results_file(agent_file, tmp_path):
    out = tmp_path / "res.json"
    proc = run_cli("--agent", f"{agent_file}:Forward", "--episodes", "2", "--workers", "1", "--scenes", "FlexibleRoom",
                   "--env-kwargs", SHORT, "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    doc = load(out)
    assert doc["schema_version"] == SCHEMA_VERSION and doc["complete"] is True
    assert doc["agent"]["spec"] == f"{agent_file}:Forward" and doc["agent"]["ranked"] is True
    assert [(r["env_id"], r["seed"], r["condition"]) for r in doc["episodes"]] == [
        ("UCEVT-FlexibleRoom-v0", 1000000, "default"), ("UCEVT-FlexibleRoom-v0", 1000001, "default")]
    for r in doc["episodes"]:
        assert {"length", "return", "end_reason", "schedule", "env_version", "timing"} <= set(r)
        assert r["length"] <= 30 and r["max_steps"] == 30 and r["schedule"][0][0] == 0
        assert r["end_reason"] in ("lost", "collision", "max_steps")
    agg = doc["aggregates"]["UCEVT-FlexibleRoom-v0"]
    assert set(agg) >= {"AR", "EL", "SR", "AR_ci", "EL_ci", "SR_ci", "n"} and agg["n"] == 2
    assert "UCEVT-FlexibleRoom-v0" in proc.stdout and "AR" in proc.stdout  # the table
    assert doc["versions"]["gymnasium"] and doc["versions"]["uc-evt-bench"]


def test_same_seed_gives_the_same_file_on_pool_and_serial(tmp_path):
    outs = [tmp_path / f"r{k}.json" for k in range(2)]
    for out, workers in zip(outs, ("2", "1")):
        proc = run_cli("--agent", "random", "--protocol", "speed", "--episodes", "2", "--workers", workers,
                       "--env-kwargs", SHORT, "--out", str(out), "--quiet", cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
    a, b = (load(o) for o in outs)
    assert deterministic_view(a) == deterministic_view(b)
    assert list(a["aggregates"]) == [f"UCEVT-FlexibleRoom-v0[speed={v}]" for v in ("0.5", "1.0", "2.0")]
    assert a["timing"]["sessions"][0]["executor"] == "process"


# Long enough episodes that a run is still going 0.3 s after its first save, on an idle machine too
# (30-step episodes finished all eight before the signal arrived).
LONGER = '{"max_steps": 200}'


def _run_until_interrupted(out, tmp_path, sig, workers):
    args = [sys.executable, "-m", "uc_evt_bench.run", "--agent", "baselines.bbox_pid:BBoxPID", "--episodes", "8",
            "--workers", workers, "--scenes", "FlexibleRoom", "--env-kwargs", LONGER, "--out", str(out), "--quiet"]
    # SIGINT as at a terminal, even when these tests run in a background job, which inherits SIGINT ignored (the
    # run would then finish and exit 0).
    proc = subprocess.Popen(args, cwd=tmp_path, env=cli_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while not out.exists() and time.monotonic() < deadline:  # the first episode is saved at once
        time.sleep(0.01)
    time.sleep(0.3)
    workers_before = children(proc.pid)
    proc.send_signal(sig)
    proc.communicate(timeout=30)  # an interrupted pool stops its running episodes rather than wait for them
    # A killed run cannot stop its workers; after SIGINT or SIGTERM none may live on (checked where /proc is).
    if sig != signal.SIGKILL and PROC_AVAILABLE:
        deadline = time.monotonic() + 10
        while any(alive(pid) for pid in workers_before) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert int(workers) < 2 or workers_before, "the pool's workers were not found"
        assert not [pid for pid in workers_before if alive(pid)], "workers outlived the interrupted run"
    return proc.returncode


@pytest.mark.parametrize("sig, workers", [(signal.SIGINT, "2"), (signal.SIGTERM, "2"), (signal.SIGKILL, "1")])
def test_interrupted_run_resumes_to_the_uninterrupted_result(tmp_path, sig, workers):
    full, part = tmp_path / "full.json", tmp_path / "part.json"
    assert run_cli("--agent", "baselines.bbox_pid:BBoxPID", "--episodes", "8", "--workers", "1", "--scenes",
                   "FlexibleRoom", "--env-kwargs", LONGER, "--out", str(full), "--quiet", cwd=tmp_path).returncode == 0
    code = _run_until_interrupted(part, tmp_path, sig, workers)
    kept = load(part)
    assert code != 0 and not kept["complete"] and 1 <= len(kept["episodes"]) < 8
    proc = run_cli("--agent", "baselines.bbox_pid:BBoxPID", "--episodes", "8", "--workers", "1", "--scenes",
                   "FlexibleRoom", "--env-kwargs", LONGER, "--out", str(part), "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    resumed = load(part)
    assert [r["seed"] for r in resumed["episodes"]] == list(range(1000000, 1000008))  # none lost, none twice
    assert deterministic_view(resumed) == deterministic_view(load(full))
    assert len(resumed["timing"]["sessions"]) == 2


def test_resume_with_other_settings_is_refused(tmp_path):
    out = tmp_path / "r.json"
    assert run_cli("--agent", "random", "--episodes", "1", "--workers", "1", "--scenes", "FlexibleRoom", "--env-kwargs",
                   SHORT, "--out", str(out), "--quiet", cwd=tmp_path).returncode == 0
    proc = run_cli("--agent", "random", "--episodes", "1", "--workers", "1", "--seed", "5", "--scenes", "FlexibleRoom",
                   "--env-kwargs", SHORT, "--out", str(out), "--quiet", cwd=tmp_path)
    assert proc.returncode == 2 and "different 'run'" in proc.stderr and "--overwrite" in proc.stderr


@pytest.mark.parametrize("mode, episodes, message, kept", [
    ("raise", 4, "raised RuntimeError: my tracker broke in act() at step 0 of UCEVT-FlexibleRoom-v0 [default] seed "
                 "1000002", [1000000, 1000001]),
    # the fourth act() of the second episode: steps 0, 1 and 2 were played
    ("nan", 3, "returned [nan, 0.0] in act() at step 3 of UCEVT-FlexibleRoom-v0 [default] seed 1000001; an action is "
               "2 finite numbers", [1000000]),
])
def test_failing_agent_names_the_episode_and_step_and_keeps_finished_episodes(tmp_path, mode, episodes, message, kept):
    path = tmp_path / "crashes.py"
    path.write_text(CRASHING)
    out = tmp_path / "r.json"
    proc = run_cli("--agent", f"{path}:Crashes", "--episodes", str(episodes), "--workers", "1", "--scenes",
                   "FlexibleRoom", "--env-kwargs", SHORT, "--out", str(out), "--quiet", cwd=tmp_path, CRASH_MODE=mode)
    assert proc.returncode == 1
    assert f"agent '{path}:Crashes' {message}" in proc.stderr and "rerun the same command to resume" in proc.stderr
    assert [r["seed"] for r in load(out)["episodes"]] == kept


def test_dead_worker_keeps_finished_episodes_and_resume_completes(tmp_path):
    path = tmp_path / "crashes.py"
    path.write_text(CRASHING)
    out, clean = tmp_path / "r.json", tmp_path / "clean.json"
    args = ("--agent", f"{path}:Crashes", "--episodes", "6", "--workers", "2", "--scenes", "FlexibleRoom",
            "--env-kwargs", SHORT, "--quiet")
    proc = run_cli(*args, "--out", str(out), cwd=tmp_path, CRASH_MODE="exit")
    assert proc.returncode == 1 and "worker process running agent" in proc.stderr and "died" in proc.stderr
    kept = load(out)["episodes"]
    assert len(kept) >= 2 and 1000004 not in [r["seed"] for r in kept]
    assert run_cli(*args, "--out", str(clean), cwd=tmp_path).returncode == 0
    clean_records = {r["seed"]: r for r in deterministic_view(load(clean))["episodes"]}
    assert all(clean_records[r["seed"]] == r for r in deterministic_view(load(out))["episodes"])
    assert run_cli(*args, "--out", str(out), cwd=tmp_path).returncode == 0  # resume, no crash this time
    assert deterministic_view(load(out)) == deterministic_view(load(clean))


def test_fixed_latency_repeats_the_previous_action(tmp_path):
    # 0.25 s per decision at 10 Hz: each decision costs 2 stale steps + 1 step, so 30 steps are 10 decisions.
    out = tmp_path / "r.json"
    proc = run_cli("--agent", "state-pid", "--episodes", "1", "--workers", "1", "--latency", "0.25", "--scenes",
                   "FlexibleRoom", "--env-kwargs", SHORT, "--out", str(out), "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    doc = load(out)
    [r] = doc["episodes"]
    assert doc["run"]["latency_s"] == 0.25 and doc["agent"]["privileged"] is True
    assert r["length"] == 30 and r["decisions"] == 10 and r["stale_steps"] == 20


def test_bad_arguments_are_clear_errors(tmp_path):
    proc = run_cli("--agent", "nobody", "--out", str(tmp_path / "r.json"), cwd=tmp_path)
    assert proc.returncode == 2 and "agent 'nobody' is not a registered name" in proc.stderr
    proc = run_cli("--agent", "random", "--scenes", "Atlantis", cwd=tmp_path)
    assert proc.returncode == 2 and "unknown scene 'Atlantis'" in proc.stderr


@pytest.mark.parametrize("env_kwargs, message", [
    ('{"max_stepz": 30}', 'error: --env-kwargs {"max_stepz": 30} on UCEVT-Suburb-v0: the env takes no argument '
                          "'max_stepz'; it takes scene, obs_size,"),
    ('{"max_steps": 3}', 'error: --env-kwargs {"max_steps": 3} on UCEVT-Suburb-v0: n_switches must be an int in '
                         '[0, max_steps = 3), got 4'),
])
def test_bad_env_kwargs_are_one_clear_error_before_any_episode(tmp_path, env_kwargs, message):
    # Checked in the main process on each condition's env (Suburb's, the only scene here), not in the workers.
    out = tmp_path / "r.json"
    proc = run_cli("--agent", "random", "--scenes", "Suburb", "--episodes", "1", "--workers", "2",
                   "--env-kwargs", env_kwargs, "--out", str(out), "--quiet", cwd=tmp_path)
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()



def test_agent_kwargs_are_recorded_and_a_resume_with_other_ones_is_refused(tmp_path):
    (tmp_path / "turner.py").write_text(TURNER_FILE)
    out = tmp_path / "r.json"
    common = ("--agent", "turner.py:Turner", "--scenes", "FlexibleRoom", "--episodes", "1", "--workers", "1",
              "--env-kwargs", SHORT, "--out", str(out), "--quiet")
    proc = run_cli(*common, "--agent-kwargs", '{"turn": 0.5}', cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert load(out)["agent"]["kwargs"] == {"turn": 0.5}
    proc = run_cli(*common, "--agent-kwargs", '{"turn": -0.5}', cwd=tmp_path)
    assert proc.returncode == 2 and "was made with a different 'agent'" in proc.stderr, proc.stderr
    proc = run_cli(*common, "--agent-kwargs", "[0.5]", cwd=tmp_path)
    assert proc.returncode == 2 and "--agent-kwargs must be a JSON object, got '[0.5]'" in proc.stderr, proc.stderr

SLOW = '''
import time
import numpy as np

class Slow:
    def reset(self, seed=None):
        pass

    def act(self, observation):
        time.sleep(0.12)  # 0.12 s of "compute": more than one 0.1 s control period, less than two
        return np.array([0.0, 0.0], dtype=np.float32)
'''


def test_realtime_charges_measured_compute_time(tmp_path):
    # 0.12 s < L < 0.2 s costs 1 stale step per decision, so 30 steps are 15 decisions and 15 stale steps.
    path = tmp_path / "slow.py"
    path.write_text(SLOW)
    doc = evaluate(RunConfig(agent=f"{path}:Slow", scenes="FlexibleRoom", episodes=1, env_kwargs=(("max_steps", 30),),
                             clock=Clock(realtime=True), out=tmp_path / "r.json", workers=1, progress=False))
    [r] = doc["episodes"]
    assert doc["run"]["realtime"] is True
    if r["length"] == 30:  # standing still, the target may walk out of sight first; then the ratio still holds
        assert (r["decisions"], r["stale_steps"]) == (15, 15)
    assert r["stale_steps"] in (r["decisions"], r["decisions"] - 1)
    assert r["timing"]["act_ms_p50"] >= 120


def test_zero_workers_is_refused(tmp_path):
    with pytest.raises(ValueError, match="--workers must be >= 1"):
        evaluate(RunConfig(agent="random", workers=0, out=tmp_path / "r.json"))


def test_a_value_error_from_a_bug_is_a_failure_with_its_traceback_not_bad_input(tmp_path, monkeypatch, capsys):
    # Only Refused (and the MKL branch mismatch) is bad input: exit 2, one line. A ValueError raised by a bug in the
    # runner or an env keeps its traceback and exits 1, with the note that finished episodes are kept.
    from uc_evt_bench import run

    def broken(cfg):
        raise ValueError("operands could not be broadcast together")

    monkeypatch.setattr(run, "evaluate", broken)
    assert run.main(["--agent", "random", "--out", str(tmp_path / "r.json"), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and "ValueError: operands could not be broadcast together" in err
    assert "rerun the same command to resume" in err
    monkeypatch.undo()
    assert run.main(["--agent", "random", "--workers", "0", "--out", str(tmp_path / "r.json"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err == "error: --workers must be >= 1, got 0\n"
