"""MKL's branch read from MKL itself: an episode played in another rounding mode than ``MKL_CBWR`` names is
refused, so a results file never records a mode its episodes were not played with.

Each case is a fresh interpreter, since MKL reads ``MKL_CBWR`` once, at its first call.
"""

import json
import platform

import pytest

from fresh_python import last_line, run
from uc_evt_bench.runner.mkl_branch import expected_branch

torch = pytest.importorskip("torch")
needs_mkl = pytest.mark.skipif(platform.system() != "Linux" or not torch.backends.mkl.is_available(),
                               reason="reads MKL inside libtorch_cpu.so")

# one 5-step episode of a torch agent (the shipped hievt) through the runner's run_episode
EPISODE = """
from uc_evt_bench.hievt.agent import HIEVTAgent
from uc_evt_bench.runner.episode import make_env, run_episode
from uc_evt_bench.runner.mkl_branch import branch_in_force
from uc_evt_bench.runner.protocols import make_jobs
job = make_jobs("main", "FlexibleRoom", 1, env_kwargs=(("max_steps", 5),))[0]
try:
    record = run_episode(HIEVTAgent(), "hievt", make_env(job), job)
    print(json.dumps({"branch": branch_in_force(), "length": record["length"]}))
except Exception as e:
    print(json.dumps({"branch": branch_in_force(), "error": type(e).__name__, "message": str(e)}))
"""


def play(before: str = "", **env) -> dict:
    code = "import json\n" + before + "\nimport uc_evt_bench\n" + EPISODE
    return json.loads(last_line(["-c", code], OMP_NUM_THREADS="1", **env))


@needs_mkl
def test_an_episode_in_the_branch_the_package_sets_is_recorded():
    assert play() == {"branch": "COMPATIBLE", "length": 5}
    assert play(MKL_CBWR="AUTO") == {"branch": "AUTO", "length": 5}  # a branch asked for is one MKL runs


@needs_mkl
def test_torch_computing_before_the_package_is_imported_is_refused():
    out = play("import torch; torch.ones(8, 8) @ torch.ones(8, 8)")
    # MKL started with the variable unset, so it chose by the CPU while the environment now says COMPATIBLE
    assert out["branch"] == "OFF" and out["error"] == "MKLBranchMismatch"
    assert "MKL_CBWR is 'COMPATIBLE' now, but MKL reads it only once, at torch's first computation" in out["message"]


@needs_mkl
def test_a_branch_mkl_does_not_know_is_refused_by_the_runner(tmp_path):
    done = run(["-m", "uc_evt_bench.run", "--agent", "hievt", "--scenes", "FlexibleRoom", "--episodes", "1",
                "--env-kwargs", '{"max_steps": 5}', "--workers", "1", "--quiet", "--out", str(tmp_path / "r.json")],
               MKL_CBWR="AVX3")
    assert done.returncode == 2  # a setting to mend, as a bad argument is
    assert "MKL rounds in its AUTO branch: MKL_CBWR='AVX3' names no branch MKL knows" in done.stderr
    assert json.loads((tmp_path / "r.json").read_text())["episodes"] == []  # nothing recorded


def test_the_branch_asked_for_is_the_first_word_of_the_variable(monkeypatch):
    monkeypatch.setenv("MKL_CBWR", " avx2,strict")
    assert expected_branch() == "AVX2"
    monkeypatch.delenv("MKL_CBWR")
    assert expected_branch() == "OFF"  # MKL's answer when left to choose by the CPU
