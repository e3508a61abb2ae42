"""scripts/belief_truth.py, the privileged diagnostics of hievt-search-map's belief world: hand-worked frames."""

import importlib.util
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from uc_evt_bench.hievt.mapchase import BeliefPlannedOracle
from uc_evt_bench.world.navigation import OccupancyGrid

_SPEC = importlib.util.spec_from_file_location("belief_truth",
                                               Path(__file__).parents[1] / "scripts" / "belief_truth.py")
belief_truth = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(belief_truth)


def _world():
    """A 10 m x 10 m scene of 0.2 m cells with one obstacle cell, x in [2.0, 2.2), y in [5.0, 5.2); the tracker at
    (2, 3) facing +y (yaw 90°), the target at (2, 6)."""
    blocked = np.zeros((50, 50), bool)
    blocked[10, 25] = True
    grid = OccupancyGrid((0.0, 0.0), 0.2, blocked, np.zeros((50, 50), np.float32))
    return SimpleNamespace(tracker=SimpleNamespace(x=2.0, y=3.0, yaw=math.pi / 2), scene=SimpleNamespace(grid=grid),
                           target=SimpleNamespace(walker=SimpleNamespace(x=2.0, y=6.0)))


def test_the_true_grid_is_laid_into_the_maps_frame_by_the_true_pose():
    truth = belief_truth.TruthGridMap()
    truth.world = _world()
    blocked = truth.blocked()  # the map's pose: (15, 15), yaw 0 (facing +x), its 0.1 m cells
    # the obstacle's cell centre (2.1, 5.1) is 2.1 m ahead and 0.1 m right of the true tracker: in the map's frame
    # (15 + 2.1, 15 - 0.1) = (17.1, 14.9), map cell (171, 149); the 0.2 m cell, 2.0-2.2 m ahead and 0-0.2 m right,
    # covers map x 17.0-17.2 and y 14.8-15.0: map cells 170-171 x 148-149
    assert blocked[171, 149] and blocked[170:172, 148:150].all()
    assert blocked[165:180, 140:160].sum() == 4
    assert not blocked[150, 150]  # where the tracker stands
    i, j, inside = truth.scene_cells()  # map cell (150, 150), at (15.05, 15.05): 0.05 m ahead, 0.05 m left
    assert (i[150, 150], j[150, 150], inside[150, 150]) == (9, 15, True)  # world (1.95, 3.05)
    assert blocked[150, 250]  # 10 m to the map's right: 10 m behind the true tracker, off the scene
    truth.score[170, 149] = 1  # a cell the masks hold evidence on
    seen = belief_truth.TruthSeenMap()
    seen.world, seen.score = truth.world, truth.score
    assert np.argwhere(seen.blocked()).tolist() == [[170, 149]]


def test_the_truth_target_chase_puts_the_target_where_it_stands():
    chase = belief_truth.TruthChase(truth_target=True)
    chase.bind(_world())
    chase.step = 1
    chase._record()  # 3 m ahead of the true tracker: 3 m ahead of the map's, (18, 15)
    assert np.allclose(chase.target_xy, (18.0, 15.0))
    chase.world.target.walker.x, chase.world.target.walker.y = 3.0, 3.0  # facing +y, +x is 1 m to the right
    chase._carry_on()  # hidden: still the truth, 1 m right of the map's tracker, (15, 14)
    assert np.allclose(chase.target_xy, (15.0, 14.0)) and chase.hidden_steps == 1
    assert chase._cut((0.5, 0.5, 0.1, 0.3))  # no box is read


def test_the_split_truth_target_chases_know_the_target_only_while_hidden_or_only_while_seen():
    hidden = belief_truth.HiddenTruthChase()
    hidden.bind(_world())
    hidden.step, hidden.box_polar = 1, (200.0, 0.0)  # the box puts it 2 m ahead
    hidden._record()
    assert np.allclose(hidden.target_xy, (17.0, 15.0)) and not hidden._cut((0.5, 0.5, 0.1, 0.3))
    hidden._carry_on()  # hidden: the truth, 3 m ahead
    assert np.allclose(hidden.target_xy, (18.0, 15.0))
    seen = belief_truth.SeenTruthChase()
    seen.bind(_world())
    for step in range(1, 11):  # seen for 1 s walking 0.1 m a step to the true tracker's right (the map's -y)
        seen.step = step
        seen.world.target.walker.x = 2.0 + 0.1 * step
        seen._record()
    assert np.allclose(seen.target_xy, (18.0, 14.0)) and seen._cut((0.5, 0.5, 0.1, 0.3))
    seen.step = 11
    seen._carry_on()  # hidden: carried on at the velocity seen, 0.1 m a step
    assert np.allclose(seen.target_xy, (18.0, 13.9))


def test_false_obstacles_counts_each_blocked_cell_once_per_step():
    # 20 steps of a real ParkingLot episode: every band is counted, its wrong cells among its blocked ones
    counts = belief_truth.false_obstacles("ParkingLot", 1, 7300000, (("max_steps", 20),))
    assert set(counts) == {("ParkingLot", band) for band in belief_truth.BANDS_M}
    assert all(0 <= wrong <= blocked for wrong, blocked in counts.values())
    assert sum(blocked for _, blocked in counts.values()) > 0


def test_the_scene_s_blocked_cells_are_each_held_one_way_by_the_map():
    counts = belief_truth.map_against_truth("ParkingLot", 1, 7300000, (("max_steps", 20),))
    for c in counts.values():  # hit, believed free, forgotten and never seen split the scene's blocked cells
        assert c["hit"] + c["believed_free"] + c["forgotten"] + c["never"] == c["true"]
        assert c["hit"] == c["blocked"] - c["false"]  # what the map blocks rightly, counted from either side
    assert sum(c["true"] for c in counts.values()) > 0 and sum(c["hit"] for c in counts.values()) > 0


def test_the_true_pose_is_carried_into_the_maps_frame_from_the_first_view():
    world, view = _world(), np.zeros((64, 64, 3), np.uint8)
    pose = belief_truth.TruthPoseMap()
    pose.world = world
    pose.observe(view)  # the first view: the map's pose (15, 15, 0) stands for the true (2, 3, 90°)
    assert (pose.x, pose.y, pose.yaw) == (15.0, 15.0, 0.0)
    world.tracker.y, world.tracker.yaw = 4.0, math.pi  # 1 m ahead, then turned 90° left
    pose.moved(np.array([1.0, 0.0]))  # no dead reckoning
    pose.observe(view)
    assert np.allclose((pose.x, pose.y, pose.yaw), (16.0, 15.0, math.pi / 2))
    pose.on_shift[-1](0.5, 0.0)  # the map scrolled by 0.5 m: the start moves with it
    pose.observe(view)
    assert np.allclose((pose.x, pose.y), (15.5, 15.0))


def test_the_seen_variant_tells_the_oracle_what_the_env_counts_as_seen(monkeypatch):
    told = []
    monkeypatch.setattr(BeliefPlannedOracle, "act", lambda self, obs, info: told.append(info["target_visible"]))
    chase = belief_truth.TruthChase(truth_visible=True)
    chase.true_info = {"target_visible": False}  # the env: too far or too far off, though pixels show it
    chase.oracle.act({"mask": None}, {"target_visible": True, "rho": 800.0})
    plain = belief_truth.TruthChase()
    plain.oracle.act({"mask": None}, {"target_visible": True, "rho": 800.0})
    assert told == [False, True]


def test_the_world_variant_lays_the_other_people_and_the_cars_into_the_maps_frame():
    world = _world()
    # people[0] is the target; another person 2 m ahead of the true tracker and 1 m to its right
    world.people = [None, SimpleNamespace(walker=SimpleNamespace(x=3.0, y=5.0))]
    cars = np.zeros((50, 50), bool)
    cars[10, 25] = True  # a car on the obstacle's cell, x in [2.0, 2.2), y in [5.0, 5.2)
    world.scene.traffic = SimpleNamespace(footprint=lambda pad_m: cars)
    chase = belief_truth.TruthChase(belief_truth.TruthPoseGridMap(), truth_target=True, truth_others=True)
    chase.bind(world)
    chase._lay_in_others()  # the map's pose (15, 15, 0): 2 m ahead and 1 m right is (17, 14)
    person = chase.oracle.world.people[1].walker
    assert np.allclose((person.x, person.y), (17.0, 14.0))
    laid = chase.oracle.world.scene.traffic.footprint(0.0)
    assert np.argwhere(laid).tolist() == [[170, 148], [170, 149], [171, 148], [171, 149]]


def _info(visible: bool = True) -> dict:
    return {"rho": 300.0, "theta": 0.0, "target_visible": visible, "goal_rho": 300.0, "goal_theta": 0.0}


def test_the_true_oracle_acts_every_step_and_drives_only_while_blocked_and_going_round():
    view = np.zeros((64, 64, 3), np.uint8)  # all floor: the watch's answer stays as set (no box)
    world = _world()
    world.people, world.scene.traffic = [None], None
    chase = belief_truth.TrueOracleChase()
    chase.reset()
    chase.bind(world)  # the obstacle stands on the line from the tracker (2, 3) to the target (2, 6)
    chase.true_info = _info()
    assert chase.action_for(view, None, 300.0, 0.0) is None  # the watch says clear ...
    assert chase.oracle.chasing and len(chase.oracle.trail) == 1  # ... though the oracle acted, and goes round
    chase.watch.blocked = True  # as after two blocked views in a row
    action = chase.action_for(view, None, 300.0, 0.0)
    assert action is not None and action.shape == (2,) and len(chase.oracle.trail) == 2
    world.scene.grid.blocked[10, 25] = False  # nothing in the way: the oracle's PID, which the agent keeps
    chase.bind(world)
    assert chase.action_for(view, None, 300.0, 0.0) is None and not chase.oracle.chasing


def test_the_every_step_chase_keeps_its_oracles_chase_through_clear_steps():
    view = np.zeros((64, 64, 3), np.uint8)
    for chase_class, keeps_a_path in ((belief_truth.TruthChase, False), (belief_truth.EveryStepChase, True)):
        world = _world()
        world.people, world.scene.traffic = [None], None
        chase = chase_class(belief_truth.TruthPoseGridMap(), truth_target=True)
        chase.bind(world)
        chase.map.observe(view)  # the map's pose (15, 15, 0) for the true (2, 3, 90°)
        chase.step = 1
        chase._record()  # the target 3 m ahead: (18, 15)
        chase.tracker.x, chase.tracker.y, chase.tracker.yaw = chase.map.x, chase.map.y, chase.map.yaw
        chase.walker.x, chase.walker.y = chase.target_xy
        chase._walk_clear(view, None, 300.0, 0.0)  # a clear step, with the obstacle between them
        assert bool(chase.oracle.path) == keeps_a_path  # the plain chase forgets its way; the other planned one
        assert (chase.planner_age == 1) == keeps_a_path
