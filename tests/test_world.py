"""The world's physics answers: walls, furniture and people block the tracker; people walk collision-free."""

import math

import numpy as np
import pytest

from uc_evt_bench.world.tracker import PERSON_RADIUS_M, TRACKER_RADIUS_M

FULL_AHEAD = np.array([1.0, 0.0], np.float32)


def test_walls_and_furniture_stop_the_tracker(make_env):
    env = make_env(distractors=0)
    env.reset(seed=0)
    world = env.unwrapped.world
    world.target.walker.path, world.target.walker.pause_left_s = [], 1e9  # keep the target out of the way
    grid, t = world.scene.grid, world.tracker
    for _ in range(300):  # 30 s at 1 m/s: far more than the 12 m room
        env.step(FULL_AHEAD)
        cell = grid.cell(t.x, t.y)
        assert grid.inside(*cell) and not world.tracker_blocked[cell]
    half = world.spec.size_m[0] / 2
    assert abs(t.x) < half - TRACKER_RADIUS_M and abs(t.y) < half - TRACKER_RADIUS_M


def test_a_person_in_the_way_blocks_the_tracker(make_env):
    env = make_env(distractors=0, n_switches=0)
    env.reset(seed=1)
    world = env.unwrapped.world
    t, w = world.tracker, world.target.walker
    w.x, w.y = t.x + 1.2 * math.cos(t.yaw), t.y + 1.2 * math.sin(t.yaw)
    w.path, w.pause_left_s = [], 1e9
    closest = math.inf
    for _ in range(20):
        env.step(FULL_AHEAD)
        closest = min(closest, math.hypot(w.x - t.x, w.y - t.y))
    assert closest >= TRACKER_RADIUS_M + PERSON_RADIUS_M - 1e-9
    assert closest == pytest.approx(TRACKER_RADIUS_M + PERSON_RADIUS_M, abs=0.1)  # it drove up to the person


def test_people_never_walk_into_obstacles(make_env):
    env = make_env(distractors=3)
    env.reset(seed=2)
    world = env.unwrapped.world
    grid = world.scene.grid
    for _ in range(300):
        env.step(np.zeros(2, np.float32))
        for person in world.people:
            assert not grid.blocked[grid.cell(person.walker.x, person.walker.y)]
