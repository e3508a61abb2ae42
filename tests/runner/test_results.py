"""The results file on its own: duplicates refused, a second writer refused, timing separated."""

import pytest

from uc_evt_bench.runner.protocols import make_jobs
from uc_evt_bench.runner.results import ResultsFile, ResultsMismatch, deterministic_view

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
