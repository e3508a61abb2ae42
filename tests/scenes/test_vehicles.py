"""Moving cars: they drive their lane, stop for whoever is in front, and block the tracker."""

import math

import numpy as np
import pybullet as p
import pytest

from uc_evt_bench.world.navigation import OccupancyGrid
from uc_evt_bench.world.vehicles import Car, Lane, Traffic


@pytest.fixture
def traffic():
    client = p.connect(p.DIRECT)
    grid = OccupancyGrid((-20.0, -20.0), 0.2, np.zeros((200, 200), bool), np.zeros((200, 200), np.float32))
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[2.0, 0.9, 0.5], physicsClientId=client)
    body = p.createMultiBody(0, -1, vis, [0, 0, 0], physicsClientId=client)
    lane = Lane(((-10.0, 0.0), (10.0, 0.0), (10.0, 5.0), (-10.0, 5.0)), 1, (4.0, 4.0), ("car",))
    t = Traffic(client, grid, (lane,), [Car(body, 0, 0.0, 4.0, (2.0, 0.9))])
    yield t
    p.disconnect(client)


def test_a_car_drives_its_speed_along_the_lane(traffic):
    car = traffic.cars[0]
    car.s = 2.0
    traffic._place(car)
    traffic.step(0.1, [], (0.0, -15.0))
    assert (car.x, car.y, car.yaw) == pytest.approx((-7.6, 0.0, 0.0))
    car.s = 19.9  # past the first corner the car heads +y
    traffic.step(0.1, [], (0.0, -15.0))
    assert (car.x, car.y) == pytest.approx((10.0, 0.3))


def test_a_car_waits_for_a_person_in_front_not_beside_or_behind(traffic):
    car = traffic.cars[0]
    car.s = 2.0
    traffic._place(car)  # at (-8, 0) heading +x
    traffic.step(0.1, [(-4.8, 0.5)], (0.0, -15.0))  # 1.2 m past the bumper, in its path
    assert car.x == pytest.approx(-8.0)
    traffic.step(0.1, [(-11.0, 0.0), (-8.0, 2.0)], (0.0, -15.0))  # behind it and 2 m beside it
    assert car.x == pytest.approx(-7.6)


def test_someone_beside_the_rear_half_does_not_stop_a_car(traffic):
    """Waiting for the tracker beside it deadlocked Suburb: the tracker cannot drive through the car."""
    car = traffic.cars[0]
    car.s = 2.0
    traffic._place(car)  # at (-8, 0) heading +x, 2 m half length, 0.9 m half width
    traffic.step(0.1, [], (-9.0, 1.3))  # the tracker 1 m behind the centre, 0.4 m off the side
    assert car.x == pytest.approx(-7.6)
    traffic.step(0.1, [(-6.6, 1.3)], (0.0, -15.0))  # a person 1 m ahead of the centre, as far off the side
    assert car.x == pytest.approx(-7.6)


def test_footprint_and_start_away_from_people(traffic):
    car = traffic.cars[0]
    car.s = 10.0
    traffic._place(car)  # at (0, 0)
    mask = traffic.footprint(0.3)
    assert mask[traffic.grid.cell(2.2, 1.1)] and not mask[traffic.grid.cell(2.5, 0.0)]
    traffic.start(np.random.default_rng(0), [(0.0, 0.0), (5.0, 5.0)])
    assert min(np.hypot(car.x - 0.0, car.y - 0.0), np.hypot(car.x - 5.0, car.y - 5.0)) > 5.0


def test_the_road_is_where_a_person_would_stop_a_car(traffic):
    road, grid = traffic.road(), traffic.grid
    # The lane's first leg runs along y = 0; the car is 0.9 m half wide, and stops for someone 0.6 m beside it.
    assert road[grid.cell(0.0, 1.3)] and road[grid.cell(0.0, -1.3)]
    assert not road[grid.cell(0.0, 1.7)] and not road[grid.cell(0.0, 2.5)]  # 2.5 m from both long legs


def test_a_waiting_target_does_not_wait_on_the_road(make_env):
    env = make_env("UCEVT-Suburb-v0", distractors=0, n_switches=0)
    env.reset(seed=0)
    world = env.unwrapped.world
    w = world.target.walker
    on_road = np.argwhere(world.road & world.planner.free)[0]
    off_road = np.argwhere(~world.road & world.planner.free)[0]
    for cell, holds in ((off_road, True), (on_road, False)):
        w.x, w.y = world.scene.grid.centre(*(int(v) for v in cell))
        world.step(0.0, 0.0, np.random.default_rng(0), target_waits=True)
        assert w.holding is holds


def test_a_car_that_came_onto_the_tracker_does_not_pin_it(make_env):
    env = make_env("UCEVT-Suburb-v0", distractors=0, n_switches=0)
    env.reset(seed=0)
    world = env.unwrapped.world
    car, t = world.scene.traffic.cars[0], world.tracker
    world.target.walker.path, world.target.walker.pause_left_s = [], 1e9
    # The tracker 1.0 m from the car's centre line: inside its footprint grown by the tracker's 0.3 m radius
    # (half width 0.9 + 0.3), facing away from the car.
    side = car.yaw + math.pi / 2
    t.x, t.y, t.yaw = car.x + 1.0 * math.cos(side), car.y + 1.0 * math.sin(side), side
    start = (t.x, t.y)
    env.step(np.array([1.0, 0.0], np.float32))
    assert math.dist(start, (t.x, t.y)) == pytest.approx(0.1)  # it drove out, a full step
