"""The protocols' fixed episodes: seeds, conditions, scene names and bad input."""

import pytest

from uc_evt_bench import registry
from uc_evt_bench.runner.episode import Clock, stale_steps
from uc_evt_bench.runner.protocols import EVALUATION_SEED, make_jobs, parse_env_kwargs


def test_main_protocol_is_every_scene_50_episodes_4_switches_same_seeds():
    jobs = make_jobs("main")
    assert len(jobs) == 50 * len(registry.env_ids())
    assert [j.seed for j in jobs[:3]] == [EVALUATION_SEED, EVALUATION_SEED + 1, EVALUATION_SEED + 2]
    assert {j.env_kwargs()["n_switches"] for j in jobs} == {4}
    per_scene = {}
    for j in jobs:
        per_scene.setdefault(j.condition.env_id, []).append(j.seed)
    assert len({tuple(s) for s in per_scene.values()}) == 1  # every scene meets the same seeds
    assert jobs[0].condition.key == jobs[0].condition.env_id


def test_speed_and_switches_conditions():
    speed = make_jobs("speed", episodes=2, seed=7)
    assert [(j.condition.label, j.seed, j.env_kwargs()["target_speed_mps"]) for j in speed] == [
        ("speed=0.5", 7, 0.5), ("speed=0.5", 8, 0.5), ("speed=1.0", 7, 1.0), ("speed=1.0", 8, 1.0),
        ("speed=2.0", 7, 2.0), ("speed=2.0", 8, 2.0)]
    assert speed[0].condition.key == "UCEVT-FlexibleRoom-v0[speed=0.5]"
    switches = make_jobs("switches", episodes=1)
    assert [j.env_kwargs()["n_switches"] for j in switches] == [1, 2, 3, 4]


def test_scene_names_and_env_kwargs():
    jobs = make_jobs("main", "flexible_room,FlexibleRoom", episodes=1, env_kwargs=parse_env_kwargs('{"max_steps": 30}'))
    assert len(jobs) == 1 and jobs[0].env_kwargs() == {"max_steps": 30, "n_switches": 4}


@pytest.mark.parametrize("call, message", [
    (lambda: make_jobs("tables"), "unknown protocol"),
    (lambda: make_jobs("main", "Atlantis"), "unknown scene 'Atlantis'"),
    (lambda: make_jobs("main", episodes=0), "--episodes"),
    (lambda: make_jobs("main", seed=-1), "--seed"),
    (lambda: make_jobs("switches", env_kwargs=(("n_switches", 2),)), "may not set n_switches"),
    (lambda: make_jobs("main", env_kwargs=(("scene", "suburb"),)), r"may not set scene: the env id names the scene"),
    (lambda: make_jobs("main", env_kwargs=(("render_mode", "rgb_array"),)), "may not set render_mode"),
    (lambda: parse_env_kwargs("[1]"), "JSON object"),
    (lambda: parse_env_kwargs("{max_steps: 3}"), "JSON object"),
    (lambda: Clock(latency_s=-1.0), "--latency"),
])
def test_bad_input_is_a_clear_error(call, message):
    with pytest.raises(ValueError, match=message):
        call()


@pytest.mark.parametrize("latency_s, stale", [(0.0, 0), (0.02, 0), (0.1, 0), (0.125, 1), (0.2, 1), (0.25, 2),
                                              (2.63, 26)])
def test_stale_steps_at_10_hz(latency_s, stale):
    # 50 FPS and 10 FPS agents keep up; OpenVLA at 8 FPS (0.125 s) loses 1 step; GPT-4o at 0.38 FPS loses 26.
    assert stale_steps(latency_s) == stale
