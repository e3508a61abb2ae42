"""The results file on its own: duplicates refused, a second writer refused, timing separated."""

import json
import os

import numpy as np
import pytest

from uc_evt_bench.jsonfile import read_json
from uc_evt_bench.runner.protocols import make_jobs
from uc_evt_bench.runner.results import (SIMD_LEVELS, ResultsFile, ResultsMismatch, cpu_kind, deterministic_view,
                                         is_x86_kind, package_versions)

JOBS = make_jobs("main", "FlexibleRoom", episodes=2, seed=10)


def record(seed, length=30):
    return {"env_id": "UCEVT-FlexibleRoom-v0", "condition": "default", "seed": seed, "index": seed - 10,
            "length": length, "max_steps": 30, "return": 1.5, "end_reason": "max_steps", "timing": {"act_ms_mean": 1.0}}


def test_episodes_are_stored_in_table_order_once(tmp_path):
    f = ResultsFile(tmp_path / "r.json", {"spec": "x"}, {"protocol": "main"}, JOBS)
    f.add(record(11), 1.0)
    with pytest.raises(ValueError, match="already run"):
        f.add(record(11), 1.0)
    with pytest.raises(ValueError, match="not part of this run"):
        f.add(record(99), 1.0)
    f.add(record(10), 2.0)
    doc = f.document()
    f.close()
    assert [r["seed"] for r in doc["episodes"]] == [10, 11] and doc["complete"]
    assert doc["aggregates"]["UCEVT-FlexibleRoom-v0"]["SR"] == 1.0
    view = deterministic_view(doc)
    assert "timing" not in view and all("timing" not in r for r in view["episodes"])


def test_a_second_writer_is_refused(tmp_path):
    first = ResultsFile(tmp_path / "r.json", {"spec": "x"}, {"protocol": "main"}, JOBS)
    with pytest.raises(ResultsMismatch, match="another run is writing"):
        ResultsFile(tmp_path / "r.json", {"spec": "x"}, {"protocol": "main"}, JOBS)
    first.close()
    ResultsFile(tmp_path / "r.json", {"spec": "x"}, {"protocol": "main"}, JOBS).close()
    assert not (tmp_path / "r.json.lock").exists()


@pytest.mark.skipif(not os.path.exists("/proc/cpuinfo"), reason="reads the CPU's model and flags from /proc/cpuinfo")
def test_a_results_file_records_the_cpu_kind_it_was_made_on(tmp_path):
    # "model name : X" and "flags : ... avx2 ..." in /proc/cpuinfo give "X, avx2" (the widest listed level)
    lines = open("/proc/cpuinfo").read().splitlines()
    model = next(v.strip() for k, _, v in (l.partition(":") for l in lines) if k.strip() == "model name")
    flags = next(v.split() for k, _, v in (l.partition(":") for l in lines) if k.strip() == "flags")
    widest = next((level for level in SIMD_LEVELS if level in flags), "no SIMD flags")
    assert cpu_kind() == f"{model}, {widest}"
    results = ResultsFile(tmp_path / "r.json", {"spec": "random"}, {"protocol": "main"},
                          make_jobs("main", "FlexibleRoom", 1))
    results.save()
    results.close()
    assert json.loads((tmp_path / "r.json").read_text())["versions"]["cpu"] == f"{model}, {widest}"


def saved_with_one_episode(path):
    """A results file at ``path`` holding the first of JOBS' two episodes."""
    first = ResultsFile(path, {"spec": "x"}, {"protocol": "main"}, JOBS)
    first.add(record(10), 1.0)
    first.save()
    first.close()
    return path


def test_a_gz_results_file_is_written_compressed_and_resumed(tmp_path):
    path = saved_with_one_episode(tmp_path / "main.json.gz")
    assert path.read_bytes()[:2] == b"\x1f\x8b"  # gzip's magic number
    resumed = ResultsFile(path, {"spec": "x"}, {"protocol": "main"}, JOBS)
    assert resumed.done() == {("UCEVT-FlexibleRoom-v0", "default", 10)}
    resumed.add(record(11), 2.0)
    resumed.close()
    assert [r["seed"] for r in read_json(path)["episodes"]] == [10, 11]


def test_a_truncated_gz_results_file_is_refused_not_overwritten(tmp_path):
    path = saved_with_one_episode(tmp_path / "main.json.gz")
    path.write_bytes(path.read_bytes()[:40])
    with pytest.raises(ResultsMismatch, match="exists but is not a readable results file"):
        ResultsFile(path, {"spec": "x"}, {"protocol": "main"}, JOBS)
    assert len(path.read_bytes()) == 40
    assert not path.with_name("main.json.gz.lock").exists()  # the refusal released its lock


def test_a_folder_as_out_is_refused_before_any_episode_even_with_overwrite(tmp_path):
    # before, --overwrite let the run play every episode and then fail to save over the folder
    for overwrite in (False, True):
        with pytest.raises(ResultsMismatch, match=f"{tmp_path} is a folder; --out takes a results file's path, "
                                                  f"e.g. {tmp_path / 'results.json'}"):
            ResultsFile(tmp_path, {"spec": "x"}, {"protocol": "main"}, JOBS, overwrite=overwrite)
    assert not tmp_path.with_name(tmp_path.name + ".lock").exists()


def test_a_run_with_other_settings_is_refused_and_leaves_the_file_free(tmp_path):
    path = saved_with_one_episode(tmp_path / "r.json")
    with pytest.raises(ResultsMismatch, match="different 'run'"):
        ResultsFile(path, {"spec": "x"}, {"protocol": "speed"}, JOBS)
    assert not (tmp_path / "r.json.lock").exists()
    # the right settings resume it at once: the refused opening holds no lock
    resumed = ResultsFile(path, {"spec": "x"}, {"protocol": "main"}, JOBS)
    assert resumed.done() == {("UCEVT-FlexibleRoom-v0", "default", 10)}
    resumed.close()


def test_a_file_holding_an_episode_the_run_does_not_have_is_refused(tmp_path):
    # e.g. a file of --episodes 3 resumed with --episodes 2: resuming would drop or mix its third episode
    path = saved_with_one_episode(tmp_path / "r.json")
    doc = json.loads(path.read_text())
    doc["episodes"][0] = record(12)
    path.write_text(json.dumps(doc))
    with pytest.raises(ResultsMismatch, match=r"holds an episode this run does not have: "
                                              r"\('UCEVT-FlexibleRoom-v0', 'default', 12\)"):
        ResultsFile(path, {"spec": "x"}, {"protocol": "main"}, JOBS)
    assert not (tmp_path / "r.json.lock").exists()


def test_the_blas_mode_is_recorded_only_when_set(monkeypatch):
    monkeypatch.delenv("MKL_CBWR", raising=False)
    assert "mkl_cbwr" not in package_versions()  # files made without it keep the header they always had
    monkeypatch.delenv("MKL_ENABLE_INSTRUCTIONS", raising=False)
    assert "mkl_instructions" not in package_versions()
    monkeypatch.setenv("MKL_CBWR", " compatible ")
    monkeypatch.setenv("MKL_ENABLE_INSTRUCTIONS", "avx2")
    assert package_versions()["mkl_cbwr"] == "COMPATIBLE" and package_versions()["mkl_instructions"] == "AVX2"


def test_x86_cpu_kinds_are_those_that_list_an_sse_or_avx_level():
    assert is_x86_kind("Intel(R) Xeon(R) Processor, avx512f") and is_x86_kind("AMD EPYC 7B13, avx2")
    assert not is_x86_kind("Apple M2, no SIMD flags") and not is_x86_kind("arm64") and not is_x86_kind(None)


def test_an_episode_s_timing_keeps_microseconds_of_act_time_and_milliseconds_of_wall_time():
    from uc_evt_bench.runner.episode import timing_summary

    # act times 0.1234567, 0.2, 0.3, 1.0000004 ms: mean 0.40586428..., median (0.2 + 0.3) / 2, p95 by numpy's linear
    # rule 0.3 + 0.85 * 0.7000004 = 0.89500034, max 1.0000004; the wall time 1.23456 s.
    got = timing_summary(np.array([0.1234567, 0.2, 0.3, 1.0000004]), 1.23456)
    assert got == {"act_ms_mean": 0.406, "act_ms_p50": 0.25, "act_ms_p95": 0.895, "act_ms_max": 1.0,
                   "episode_s": 1.235}
