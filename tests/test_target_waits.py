"""A scene's ``target_waits_s`` (once out of the tracker's sight that long, the target stands still until seen) and
``target_lead_m`` (farther than that from the tracker, it walks no faster than its nominal speed)."""

import dataclasses
import json
import math

import numpy as np
import pytest

from uc_evt_bench.envs.tracking_env import UCEVTEnv
from uc_evt_bench.world.scene import SCENES_DIR, SceneSpec

STILL = np.zeros(2, np.float32)


def _room_env(seed, user=None, **fields):
    """FlexibleRoom with scene ``fields`` replaced (and the env's ``user``), the target alone at 1 m/s, after a
    seeded reset."""
    spec = dataclasses.replace(SceneSpec.load(SCENES_DIR / "flexible_room.json"), **fields)
    env = UCEVTEnv(spec, distractors=0, n_switches=0, target_speed_mps=1.0, user=user)
    env.reset(seed=seed)
    return env


def _hidden_target_positions(target_waits_s, steps=30, user=None):
    """Turn the tracker away from the target at reset, then stand still: the target's position per step."""
    env = _room_env(3, user=user, target_waits_s=target_waits_s)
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
    assert (room.target_waits_s, room.target_lead_m, room.people_give_way_s) == (None, None, None)
    assert room.people_clearance_m == pytest.approx(0.25)
    for path in sorted(SCENES_DIR.glob("*.json")):
        spec = SceneSpec.load(path)
        if spec.split == "unseen":
            fields = (spec.target_waits_s, spec.target_lead_m, spec.people_give_way_s, spec.people_clearance_m)
            assert fields == (1.0, 2.5, 1.0, 0.3), spec.name


def _target_speeds(target_lead_m, seed, steps=100):
    """The tracker stands still; per step: the target's distance before it, its segment's factor, its speed."""
    env = _room_env(seed, target_lead_m=target_lead_m)
    world, out = env.world, []
    for _ in range(steps):
        rho_m = world.target_polar()[0] / 100.0
        _, _, term, _, _ = env.step(STILL)
        out.append((rho_m, world.target.walker.factor, world.target.walker.speed_mps))
        if term:
            break
    env.close()
    return out


@pytest.mark.parametrize("seed", [0, 1])
def test_the_target_walks_no_faster_than_its_nominal_speed_while_its_follower_lags(seed):
    """``target_lead_m``: farther than that from the tracker, a fast segment (×1.0–1.2) is walked at ×1.0."""
    paced = _target_speeds(2.5, seed)
    walking = [(rho, f, v) for rho, f, v in paced if v > 0.0]  # not pausing, nor waiting for the tracker
    assert any(rho > 2.5 and f > 1.0 for rho, f, _ in walking)  # the rule is exercised
    for rho, f, v in walking:
        assert v == pytest.approx(min(f, 1.0) if rho > 2.5 else f)  # nominal speed 1 m/s
    # Without the field every walking step is at its segment's own speed, fast ones included.
    free = [(rho, f, v) for rho, f, v in _target_speeds(None, seed) if v > 0.0]
    assert any(f > 1.0 for _, f, _ in free) and all(v == pytest.approx(f) for _, f, v in free)


def test_a_scene_file_names_its_user_or_gives_the_fields_but_not_both(tmp_path):
    raw = json.loads((SCENES_DIR / "suburb.json").read_text())
    assert raw["user"] == "keeps-follower" and "target_waits_s" not in raw  # the four fields come from the name
    (tmp_path / "both.json").write_text(json.dumps({**raw, "target_waits_s": 3.0}))
    with pytest.raises(ValueError, match="either \"user\" or the people's fields"):
        SceneSpec.load(tmp_path / "both.json")


def test_the_user_argument_gives_a_scene_the_other_split_s_people():
    """``user="keeps-follower"`` is the unseen scenes' four fields, ``"walks-on"`` FlexibleRoom's."""
    room = SceneSpec.load(SCENES_DIR / "flexible_room.json")
    suburb = SceneSpec.load(SCENES_DIR / "suburb.json")
    people = lambda s: (s.target_waits_s, s.target_lead_m, s.people_give_way_s, s.people_clearance_m)  # noqa: E731
    assert people(room.with_user("keeps-follower")) == people(suburb) == (1.0, 2.5, 1.0, 0.3)
    assert people(suburb.with_user("walks-on")) == people(room)
    assert room.with_user(None) is room
    with pytest.raises(ValueError, match="keeps-follower"):
        UCEVTEnv("flexible_room", user="waits")


def test_the_training_room_s_target_waits_with_the_keeps_follower_user():
    trace = _hidden_target_positions(None, user="keeps-follower")  # the user's 1 s replaces the field's None
    moves = [math.hypot(b[1] - a[1], b[2] - a[2]) for a, b in zip(trace, trace[1:])]
    assert all(m > 0.05 for m in moves[:9]) and all(m == 0.0 for m in moves[9:])
