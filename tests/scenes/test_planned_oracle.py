"""The planned oracle (uc_evt_bench/planned_oracle.py; scripts/scene_table.py's feasibility check): the paper's PID in
the open, a planned path round obstacles; and the teacher built on it, the PID unless the target is hidden."""

import math
from collections import deque

import gymnasium as gym
import numpy as np
import pytest

import uc_evt_bench  # noqa: F401
from uc_evt_bench import planned_oracle
from uc_evt_bench.oracle import StatePIDOracle


@pytest.fixture
def supermarket():
    env = gym.make("UCEVT-Supermarket-v0", target_speed_mps=1.0, distractors=1)
    env.reset(seed=1000)
    env.unwrapped.world.people[1].walker.x = 1e3  # the shopper is far away unless a test places them
    oracle = planned_oracle.PlannedOracle(env)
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


def _open_pair(world, oracle, low_m, high_m):
    """A free spot mid-map and one ``low_m``..``high_m`` from it in a straight walk."""
    grid, planner = world.scene.grid, oracle.planner
    cells = np.argwhere(planner.free)
    a = grid.centre(*(int(v) for v in cells[len(cells) // 2]))
    b = next(grid.centre(*(int(v) for v in c)) for c in cells
             if low_m < math.dist(a, grid.centre(*c)) < high_m
             and planner.line_is_walkable(grid.cell(*a), tuple(int(v) for v in c)))
    return a, b


def _place(world, tracker_xy, yaw, target_xy):
    world.tracker.x, world.tracker.y, world.tracker.yaw = *tracker_xy, yaw
    world.target.walker.x, world.target.walker.y = target_xy


def _facing_the_way_round(world, oracle, theta):
    """The tracker on one side of a shelf, facing the planned way's first waypoint; the target hidden beyond."""
    a, b, path = _blocked_pair(world, oracle)
    heading = math.atan2(path[0][1] - a[1], path[0][0] - a[0])
    _place(world, a, heading, b)
    oracle.path = []  # replan from here
    return a, b, heading, {"rho": 100 * math.dist(a, b), "theta": theta, "goal_rho": 350.0, "goal_theta": 0.0,
                           "target_visible": False}


def test_round_an_obstacle_it_drives_along_the_planned_path(supermarket):
    world, oracle = supermarket
    a, b, heading, info = _facing_the_way_round(world, oracle, 0.0)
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
    a, b = _open_pair(world, oracle, 2.0, 4.0)
    _place(world, a, 0.0, b)
    pid = StatePIDOracle()
    for theta, expected_turn in ((10.0, None), (-40.0, -1.0), (35.0, 1.0)):
        info = {"rho": 300.0, "theta": theta, "goal_rho": 450.0, "goal_theta": 20.0, "target_visible": True}
        pid.reset()
        oracle.pid.reset()
        action = oracle.act(None, info)
        reference = pid.act(None, {**info, "goal_rho": 250.0})  # the oracle follows within 250 cm
        assert action[0] == reference[0] and action[0] > 0.0  # 300 cm away: closer (the goal of 450 would back off)
        # within 30° of the centre the PID's own turn (towards theta* = 20°); beyond, full rate towards the target
        assert action[1] == (reference[1] if expected_turn is None else expected_turn)


def test_a_target_just_beside_it_it_turns_to_without_driving(supermarket):
    world, oracle = supermarket
    a, b = _open_pair(world, oracle, 1.1, 1.4)
    bearing = math.atan2(b[1] - a[1], b[0] - a[0])
    _place(world, a, bearing + math.radians(60), b)  # the target 60° to the right, out of the 90° view
    info = {"rho": 100 * math.dist(a, b), "theta": 60.0, "goal_rho": 350.0, "goal_theta": 0.0,
            "target_visible": False}
    oracle.path = []
    action = oracle.act(None, info)
    assert action[0] == 0.0 and action[1] == 1.0


def test_it_plans_round_a_person_in_its_way(supermarket):
    world, oracle = supermarket
    grid, planner = world.scene.grid, oracle.planner
    cells = np.argwhere(planner.free)
    # Open floor: a 3 m straight walk whose every cell is at least 1 m from any obstacle.
    roomy = ~grid.inflated(1.0)
    a, b = next((grid.centre(*(int(v) for v in c)), grid.centre(int(c[0]) + 15, int(c[1]))) for c in cells
                if roomy[tuple(c)] and roomy[int(c[0]) + 15, int(c[1])]
                and planner.line_is_walkable(tuple(int(v) for v in c), (int(c[0]) + 15, int(c[1]))))
    _place(world, a, 0.0, b)  # the target 3 m straight ahead (+x), hidden
    info = {"rho": 300.0, "theta": 0.0, "goal_rho": 250.0, "goal_theta": 0.0, "target_visible": False}
    oracle.path = []
    assert oracle.act(None, info)[1] == 0.0  # nobody in the way: straight at it
    shopper = world.people[1].walker
    shopper.x, shopper.y = a[0] + 1.5, a[1] + 0.8  # halfway, 0.8 m beside the line: not in the way
    oracle.path = []
    assert oracle.act(None, info)[1] == 0.0 and oracle.path == [b]
    shopper.x, shopper.y = a[0] + 1.5, a[1]  # halfway, on the line
    oracle.path = []
    action = oracle.act(None, info)
    first = oracle.path[0]
    assert abs(first[1] - a[1]) > 0.5  # the first waypoint is off the line, beside the shopper
    assert abs(action[1]) > 0.0


def test_a_target_near_but_round_a_corner_it_drives_to(supermarket):
    """Within 150 cm it stops only for a target in front (a collision); one round a shelf end it goes to."""
    world, oracle = supermarket
    grid, planner = world.scene.grid, oracle.planner
    cells = [tuple(int(v) for v in c) for c in np.argwhere(planner.free)]
    rng = np.random.default_rng(1)
    for k in rng.permutation(len(cells)):
        a = cells[k]
        near = [c for c in cells if 1.25 < math.dist(grid.centre(*a), grid.centre(*c)) < 1.45
                and not planner.line_is_walkable(a, c)]
        if near:
            break
    a, b = grid.centre(*a), grid.centre(*near[0])
    oracle.path = []
    _place(world, a, 0.0, b)
    path = planner.plan(a, b)
    _place(world, a, math.atan2(path[0][1] - a[1], path[0][0] - a[0]), b)  # facing the first waypoint
    info = {"rho": 100 * math.dist(a, b), "theta": 90.0, "goal_rho": 250.0, "goal_theta": 0.0,
            "target_visible": False}
    action = oracle.act(None, info)
    assert action[0] == 1.0 and abs(action[1]) < 1e-3


def _detour_trail(world, oracle):
    """Tracker spot a, target spot b round a shelf, and a way a -> m -> b that the target took: two straight legs,
    m more than 1 m off the planner's shortest way. Returns a, m, b and the footprints, one per 0.1 m."""
    planner, grid = oracle.planner, world.scene.grid
    cells = [tuple(int(v) for v in c) for c in np.argwhere(planner.free)]
    rng = np.random.default_rng(2)

    def within(c, low_m, high_m):  # free cells this far from c in a straight walk, a random sample
        return [d for d in (cells[k] for k in rng.integers(len(cells), size=400))
                if low_m < math.dist(grid.centre(*c), grid.centre(*d)) < high_m and planner.line_is_walkable(c, d)]

    for a in (cells[k] for k in rng.integers(len(cells), size=200)):
        for m in within(a, 2.0, 4.0)[:5]:
            pa, pm = grid.centre(*a), grid.centre(*m)
            for b in within(m, 2.0, 4.0):
                pb = grid.centre(*b)
                shortest = None if planner.line_is_walkable(a, b) else planner.plan(pa, pb)
                if shortest and min(_segment_to_path(pm, pa, shortest)) > 1.0:
                    legs = ((pa, pm), (pm, pb))
                    steps = [np.linspace(p, q, int(math.dist(p, q) / 0.1) + 1) for p, q in legs]
                    return pa, pm, pb, [tuple(float(v) for v in xy) for xy in np.concatenate(steps)]
    raise AssertionError("no detour found")


def _hidden_ahead(a, b):
    """The info of a hidden target at b, seen from a, dead ahead."""
    return {"rho": 100 * math.dist(a, b), "theta": 0.0, "goal_rho": 250.0, "goal_theta": 0.0, "target_visible": False}


def _segment_to_path(p, start, path):
    return [planned_oracle.segment_distance(p, u, v) for u, v in planned_oracle._legs(start, path)]


def test_round_an_obstacle_it_walks_in_the_targets_footsteps(supermarket):
    """The way the target took, from its latest footprint in a straight walk, not the planner's shorter way."""
    world, oracle = supermarket
    a, m, b, footprints = _detour_trail(world, oracle)
    info = _hidden_ahead(a, b)
    _place(world, a, math.atan2(m[1] - a[1], m[0] - a[0]), b)
    oracle.trail, oracle.path = deque(footprints, maxlen=oracle.TRAIL_STEPS), []
    action = oracle.act(None, info)
    grid = world.scene.grid
    # The latest footprint a straight walk reaches is m or one beyond it, on the leg m -> b; every third is kept.
    first = oracle.path[0]
    assert planned_oracle.segment_distance(first, m, b) < 0.15
    assert oracle.planner.line_is_walkable(grid.cell(*a), grid.cell(*first))
    assert oracle.path[-1] == b and len(oracle.path) <= len(footprints) // 3 + 2
    assert all(planned_oracle.segment_distance(p, m, b) < 0.15 for p in oracle.path)
    assert action[0] > 0.0  # on its way (facing m, the first footprint is nearly straight ahead)
    # Stuck a moment ago (strict), it takes the planned way instead: none of it runs along m -> b.
    oracle.path, oracle.strict = [], 10
    oracle.act(None, info)
    assert not all(planned_oracle.segment_distance(p, m, b) < 0.15 for p in oracle.path)


def test_footsteps_through_a_person_are_not_taken(supermarket):
    world, oracle = supermarket
    a, m, b, footprints = _detour_trail(world, oracle)
    shopper = world.people[1].walker
    k = 0.7 / math.dist(a, m)  # 0.7 m out along the first leg: in the way of every straight walk onto the trail
    shopper.x, shopper.y = a[0] + k * (m[0] - a[0]), a[1] + k * (m[1] - a[1])
    info = _hidden_ahead(a, b)
    _place(world, a, 0.0, b)
    oracle.trail, oracle.path = deque(footprints, maxlen=oracle.TRAIL_STEPS), []
    oracle.act(None, info)
    assert oracle.path and not all(planned_oracle.segment_distance(p, m, b) < 0.15 for p in oracle.path)


def test_footsteps_that_loop_too_far_round_give_way_to_the_planned_path(supermarket):
    """The footsteps are taken while they are at most TRAIL_DETOUR_M longer than the planned way, not beyond."""
    world, oracle = supermarket
    a, m, b, footprints = _detour_trail(world, oracle)
    info = _hidden_ahead(a, b)
    _place(world, a, 0.0, b)
    oracle.trail, oracle.path = deque(footprints, maxlen=oracle.TRAIL_STEPS), []
    oracle.act(None, info)
    trail_way = list(oracle.path)
    planned = oracle.planner.plan(a, b)
    extra_m = planned_oracle._length(a, trail_way) - planned_oracle._length(a, planned)
    assert extra_m > 0.0
    for allowed_m, expected in ((extra_m + 0.05, trail_way), (extra_m - 0.05, planned)):
        oracle.TRAIL_DETOUR_M = allowed_m
        oracle.trail, oracle.path = deque(footprints, maxlen=oracle.TRAIL_STEPS), []
        oracle.act(None, info)
        assert oracle.path == expected


@pytest.fixture
def teacher_expert():
    """``PIDUnlessHidden`` in the Supermarket, with the shopper out of the way."""
    env = gym.make("UCEVT-Supermarket-v0", target_speed_mps=1.0, distractors=1)
    env.reset(seed=1000)
    env.unwrapped.world.people[1].walker.x = 1e3
    expert = planned_oracle.PIDUnlessHidden(env)
    expert.reset()
    yield env.unwrapped.world, expert
    env.close()


def test_the_teacher_expert_is_the_papers_pid_while_it_sees_the_target_or_could_walk_to_it(teacher_expert):
    world, expert = teacher_expert
    a, b = _open_pair(world, expert, 2.0, 4.0)
    _place(world, a, 0.0, b)
    pid = StatePIDOracle()
    # Seen at 300 cm with a 450 cm goal: the PID backs off at full rate (error -150 cm, gain 5 cm/s per cm, far
    # past the 100 cm/s top speed), where the feasibility oracle's 250 cm cap would drive it closer. Out of view
    # (60° to the right) but a straight walk away: still the PID, which turns right at full rate (60° error,
    # 1 °/s per °, over the 30 °/s top rate) and closes the 50 cm to a 250 cm goal at full speed.
    for info in ({"rho": 300.0, "theta": 10.0, "goal_rho": 450.0, "goal_theta": 20.0, "target_visible": True},
                 {"rho": 300.0, "theta": 60.0, "goal_rho": 250.0, "goal_theta": 0.0, "target_visible": False}):
        pid.reset()
        expert.pid.reset()
        action = expert.act(None, info)
        assert np.array_equal(action, pid.act(None, info))
    assert np.array_equal(expert.act(None, {"rho": 300.0, "theta": 10.0, "goal_rho": 450.0, "goal_theta": 20.0,
                                            "target_visible": True})[:1], [-1.0])
    assert len(expert.trail) == 3 and expert.trail[-1] == b  # the footsteps are kept for a later chase


def test_the_teacher_expert_walks_round_what_hides_the_target_and_keeps_the_chase_over_a_goal_switch(teacher_expert):
    world, expert = teacher_expert
    _a, _b, _heading, info = _facing_the_way_round(world, expert, 90.0)
    action = expert.act(None, info)
    assert action[0] == 1.0 and abs(action[1]) < 1e-3  # along the planned way, where the PID would turn right
    assert not np.array_equal(action, StatePIDOracle().act(None, info))
    chase = list(expert.path)
    expert.new_goal()
    assert expert.path == chase and expert.pid.angle.integral == 0.0  # the PID restarts, the chase goes on
    info["target_visible"] = True  # seen again over the shelf's end: the PID takes over and drops the chase
    expert.act(None, info)
    assert expert.path == []
