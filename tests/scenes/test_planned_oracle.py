"""The feasibility oracle of scripts/scene_table.py: the paper's PID in the open, a planned path round obstacles."""

import importlib.util
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import uc_evt_bench  # noqa: F401
from uc_evt_bench.oracle import StatePIDOracle

_spec = importlib.util.spec_from_file_location("scene_table", Path(__file__).parents[2] / "scripts" / "scene_table.py")
scene_table = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scene_table)


@pytest.fixture
def supermarket():
    env = gym.make("UCEVT-Supermarket-v0", target_speed_mps=1.0)
    env.reset(seed=1000)
    oracle = scene_table.PlannedOracle(env)
    oracle.reset()
    yield env.unwrapped.world, oracle
    env.close()


def _blocked_pair(world, oracle):
    """Two free spots 3-5 m apart that no straight walk joins (a shelf between), and the planned path."""
    planner, grid = oracle.planner, world.scene.grid
    cells = np.argwhere(planner.free)
    rng = np.random.default_rng(0)
    for _ in range(5000):
        a, b = (tuple(int(v) for v in cells[k]) for k in rng.integers(len(cells), size=2))
        pa, pb = grid.centre(*a), grid.centre(*b)
        if 3.0 < math.dist(pa, pb) < 5.0 and not planner.line_is_walkable(a, b):
            path = planner.plan(pa, pb)
            if path and len(path) > 1:
                return pa, pb, path
    raise AssertionError("no blocked pair found")


def _place(world, tracker_xy, yaw, target_xy):
    world.tracker.x, world.tracker.y, world.tracker.yaw = *tracker_xy, yaw
    world.target.walker.x, world.target.walker.y = target_xy


def test_round_an_obstacle_it_drives_along_the_planned_path(supermarket):
    world, oracle = supermarket
    a, b, path = _blocked_pair(world, oracle)
    heading = math.atan2(path[0][1] - a[1], path[0][0] - a[0])
    info = {"rho": 100 * math.dist(a, b), "theta": 0.0, "goal_rho": 350.0, "goal_theta": 0.0,
            "target_visible": False}
    _place(world, a, heading, b)
    oracle.path = []  # replan from here
    action = oracle.act(None, info)
    assert action[0] == 1.0 and abs(action[1]) < 1e-3  # facing the first waypoint: full speed, no turn
    _place(world, a, heading + math.pi / 2, b)  # the waypoint is now 90° to the right
    oracle.path = []
    action = oracle.act(None, info)
    assert action[0] == 0.0 and action[1] == 1.0  # stop and turn right at full rate
    _place(world, a, heading - math.radians(30), b)  # 30° to the left: 0.6 of full speed, turning left
    oracle.path = []
    action = oracle.act(None, info)
    assert action[0] == pytest.approx(0.6) and action[1] == -1.0


def test_in_the_open_it_is_the_papers_pid_that_keeps_the_target_in_view(supermarket):
    world, oracle = supermarket
    grid, planner = world.scene.grid, oracle.planner
    cells = np.argwhere(planner.free)
    a = grid.centre(*(int(v) for v in cells[len(cells) // 2]))
    b = next(grid.centre(*(int(v) for v in c)) for c in cells
             if 2.0 < math.dist(a, grid.centre(*c)) < 4.0
             and planner.line_is_walkable(grid.cell(*a), tuple(int(v) for v in c)))
    _place(world, a, 0.0, b)
    pid = StatePIDOracle()
    for theta, expected_turn in ((10.0, None), (-40.0, -1.0), (35.0, 1.0)):
        info = {"rho": 300.0, "theta": theta, "goal_rho": 350.0, "goal_theta": 20.0, "target_visible": True}
        pid.reset()
        oracle.pid.reset()
        action, reference = oracle.act(None, info), pid.act(None, info)
        assert action[0] == reference[0]
        # within 30° of the centre the PID's own turn (towards theta* = 20°); beyond, full rate towards the target
        assert action[1] == (reference[1] if expected_turn is None else expected_turn)
