"""Moving cars: they drive their lane, stop for whoever is in front, and block the tracker."""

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


def test_footprint_and_start_away_from_people(traffic):
    car = traffic.cars[0]
    car.s = 10.0
    traffic._place(car)  # at (0, 0)
    mask = traffic.footprint(0.3)
    assert mask[traffic.grid.cell(2.2, 1.1)] and not mask[traffic.grid.cell(2.5, 0.0)]
    traffic.start(np.random.default_rng(0), [(0.0, 0.0), (5.0, 5.0)])
    assert min(np.hypot(car.x - 0.0, car.y - 0.0), np.hypot(car.x - 5.0, car.y - 5.0)) > 5.0
