"""The Ray executor on a local Ray instance gives the same records as the process pool."""

import pytest

from uc_evt_bench.runner.evaluate import RunConfig, evaluate
from uc_evt_bench.runner.results import deterministic_view

ray = pytest.importorskip("ray",
                          reason="ray is not installed (pip install 'uc-evt-bench[ray]'; Ray core, not ray[rllib])")


def test_ray_matches_the_process_pool(tmp_path, monkeypatch):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)  # a local instance, not somebody's cluster
    common = dict(agent="bbox-pid", scenes="FlexibleRoom", episodes=2, env_kwargs=(("max_steps", 30),), workers=2,
                  progress=False)
    pool = evaluate(RunConfig(**common, out=tmp_path / "pool.json", executor="process"))
    try:
        on_ray = evaluate(RunConfig(**common, out=tmp_path / "ray.json", executor="ray"))
    finally:
        ray.shutdown()
    assert deterministic_view(on_ray) == deterministic_view(pool)
    assert on_ray["timing"]["sessions"][0]["executor"] == "ray" and len(on_ray["episodes"]) == 2
