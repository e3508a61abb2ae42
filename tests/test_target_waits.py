"""A scene's ``target_waits_s``: once out of the tracker's sight that long, the target stands still until seen."""

import dataclasses
import math

import numpy as np
import pytest

from uc_evt_bench.envs.tracking_env import UCEVTEnv
from uc_evt_bench.world.scene import SCENES_DIR, SceneSpec

STILL = np.zeros(2, np.float32)


def _hidden_target_positions(target_waits_s, steps=30):
    """Turn the tracker away from the target at reset, then stand still: the target's position per step."""
    spec = dataclasses.replace(SceneSpec.load(SCENES_DIR / "flexible_room.json"), target_waits_s=target_waits_s)
    env = UCEVTEnv(spec, distractors=0, n_switches=0, target_speed_mps=1.0)
    env.reset(seed=3)
    world = env.world
    world.tracker.yaw += math.pi  # the target is now behind the tracker
    walker, out = world.target.walker, []
    for _ in range(steps):
        _, _, _, _, info = env.step(STILL)
        out.append((info["lost_steps"], walker.x, walker.y))
    env.close()
    return out


def test_the_target_stands_still_from_one_second_hidden_until_seen():
    trace = _hidden_target_positions(1.0)
    assert [lost for lost, _, _ in trace] == list(range(1, 31))  # hidden all along
    moves = [math.hypot(b[1] - a[1], b[2] - a[2]) for a, b in zip(trace, trace[1:])]
    # The step that starts with 10 hidden steps (1.0 s) behind it is the first with the target standing.
    assert all(m > 0.05 for m in moves[:9]) and all(m == 0.0 for m in moves[9:])


def test_without_the_field_the_target_walks_on():
    trace = _hidden_target_positions(None)
    moves = [math.hypot(b[1] - a[1], b[2] - a[2]) for a, b in zip(trace, trace[1:])]
    assert sum(m > 0.05 for m in moves[9:]) > 10


def test_the_training_room_target_walks_on_and_the_unseen_scenes_target_waits():
    """FlexibleRoom keeps the walk its dataset was collected with."""
    room = SceneSpec.load(SCENES_DIR / "flexible_room.json")
    assert room.target_waits_s is None and room.people_clearance_m == pytest.approx(0.25)
    for path in sorted(SCENES_DIR.glob("*.json")):
        spec = SceneSpec.load(path)
        if spec.split == "unseen":
            assert (spec.target_waits_s, spec.people_clearance_m) == (1.0, 0.3), spec.name
