"""Camera geometry: hand-worked boxes, the round trip, and agreement with the renderer."""

import math

import numpy as np
import pytest

from uc_evt_bench.geometry import bbox_iou, bbox_to_polar, bbox_top_to_polar, clip_bbox, polar_to_bbox
from uc_evt_bench.world.humanoid import pose_humanoid
from uc_evt_bench.world.scene import SCENES_DIR, SceneSpec
from uc_evt_bench.world.world import World


def test_box_of_a_person_straight_ahead_at_two_metres():
    cx, cy, w, h = polar_to_bbox(200, 0)
    # focal 0.5 (90 deg HFOV); top 0.5 - 0.5*0.75/2 = 0.3125, bottom 0.5 + 0.5*1/2 = 0.75
    assert cx == pytest.approx(0.5)
    assert h == pytest.approx(0.4375) and cy == pytest.approx(0.53125)
    assert w == pytest.approx(0.5 * 0.53 / 2)


def test_left_is_smaller_cx_and_closer_is_bigger_and_lower():
    assert polar_to_bbox(350, -20)[0] == pytest.approx(0.5 - 0.5 * math.tan(math.radians(20)))
    near, far = polar_to_bbox(200, 0), polar_to_bbox(450, 0)
    assert near[3] > far[3] and near[1] > far[1]


@pytest.mark.parametrize("rho, theta", [(200, 0), (350, -20), (350, 20), (450, 0), (600, 25), (120, -40)])
def test_round_trip(rho, theta):
    assert bbox_to_polar(polar_to_bbox(rho, theta)) == pytest.approx((rho, theta))


@pytest.mark.parametrize("rho, theta", [(200, 0), (350, -20), (600, 25)])
def test_the_top_edge_gives_the_distance_of_a_box_cut_short_from_below(rho, theta):
    cx, cy, w, h = polar_to_bbox(rho, theta)
    assert bbox_top_to_polar((cx, cy, w, h)) == pytest.approx((rho, theta))
    cut = (cx, cy - h / 4, w, h / 2)  # the lower half hidden: the same top edge
    assert bbox_top_to_polar(cut) == pytest.approx((rho, theta))
    assert bbox_to_polar(cut)[0] == pytest.approx(2 * rho)  # by its height it would read twice as far


def test_the_top_edge_reads_a_hand_worked_distance_and_nothing_at_the_horizon():
    # head at 0.375 of the image, 0.125 above the horizon: 0.5 x 0.75 m (1.75 - 1.0, above the camera) / 0.125 = 3 m
    assert bbox_top_to_polar((0.5, 0.45, 0.05, 0.15)) == pytest.approx((300.0, 0.0))
    assert bbox_top_to_polar((0.5, 0.6, 0.05, 0.2)) is None  # its top on the horizon: no standing head is there


def test_iou_and_clip_hand_worked():
    assert bbox_iou((0.5, 0.5, 0.2, 0.2), (0.6, 0.5, 0.2, 0.2)) == pytest.approx(0.02 / 0.06)
    assert bbox_iou((0.5, 0.5, 0, 0), (0.5, 0.5, 0, 0)) == 0.0
    assert clip_bbox((0.95, 0.5, 0.2, 0.4)) == pytest.approx((0.925, 0.5, 0.15, 0.4))


def test_bad_geometry_input_says_what_was_expected():
    with pytest.raises(ValueError, match="rho_cm must be > 0"):
        polar_to_bbox(0, 0)
    with pytest.raises(ValueError, match=r"\(cx, cy, w, h\)"):
        bbox_to_polar((0.5, 0.5, 0.1))


@pytest.fixture(scope="module")
def empty_room():
    spec = SceneSpec.load(SCENES_DIR / "flexible_room.json")
    from dataclasses import replace
    world = World(replace(spec, furniture_count=(0, 0)), 64)
    rng = np.random.default_rng(0)
    world.reset(rng, rng, 0, 0.0, (0.5, 1.0))
    yield world
    world.close()


@pytest.mark.parametrize("rho, theta", [(200, 0), (350, -20), (350, 20), (450, 0), (600, 10)])
def test_renderer_agrees_with_the_geometry(empty_room, rho, theta):
    world = empty_room
    t, person = world.tracker, world.target
    t.x, t.y, t.yaw = -4.0, 0.0, 0.0
    bearing = -math.radians(theta)
    x, y = t.x + rho / 100 * math.cos(bearing), t.y + rho / 100 * math.sin(bearing)
    pose_humanoid(world.client, person.body, person.variant, x, y, 0.0, 0.0, 0.0, 0.0)  # standing, facing away
    box = world.render(256).target_bbox
    expected = polar_to_bbox(rho, theta)
    scale = person.variant.height_m / 1.75
    assert box[0] == pytest.approx(expected[0], abs=0.01)
    assert box[3] == pytest.approx(expected[3] * scale, rel=0.06)
    got_rho, got_theta = bbox_to_polar(box)
    assert got_rho == pytest.approx(rho / scale, rel=0.06)  # a taller person looks closer
    assert got_theta == pytest.approx(theta, abs=1.0)
