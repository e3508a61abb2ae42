"""The nine unseen scenes: registered and tagged, a fixed default layout with seeded variants, sound navigation,
and different in what matters (occlusion, elevation levels, obstacle cover: the table is printed)."""

import gymnasium as gym
import numpy as np
import pytest
from scipy import ndimage

from uc_evt_bench import env_ids
from uc_evt_bench.oracle import StatePIDOracle
from uc_evt_bench.world import categories
from uc_evt_bench.world.scene import SCENES_DIR, SceneSpec, scene_file
from uc_evt_bench.world.terrain import elevation_levels

UNSEEN = env_ids("unseen")
MULTI_LEVEL = {"UCEVT-BrassGardens-v0", "UCEVT-ModularOldTown-v0", "UCEVT-RoofCity-v0"}


def _world(env_id, **kwargs):
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    return env, env.unwrapped.world


def test_nine_unseen_scenes_are_registered_from_their_files():
    names = {"Suburb", "Supermarket", "ParkingLot", "OldFactory", "ContainerYard", "DesertRuins", "BrassGardens",
             "ModularOldTown", "RoofCity"}
    assert set(UNSEEN) == {f"UCEVT-{n}-v0" for n in names}
    for path in SCENES_DIR.glob("*.json"):
        spec = SceneSpec.load(path)
        assert spec.randomise_by_default == (spec.split == "train")


def test_the_training_only_room_hides_the_whole_person_and_is_not_registered():
    """FlexibleRoomOccluders: FlexibleRoom's furniture plus three kinds that stand above the 1 m camera."""
    assert "UCEVT-FlexibleRoomOccluders-v0" not in env_ids() and len(env_ids()) == 10
    room = SceneSpec.load(SCENES_DIR / "flexible_room.json")
    occluders = SceneSpec.load(scene_file("flexible_room_occluders"))
    tops = {k.kind: max(z + hz for _dx, _dy, z, _hx, _hy, hz in k.parts) for k in occluders.furniture}
    assert max(max(z + hz for *_, z, _hx, _hy, hz in k.parts) for k in room.furniture if k.kind != "pillar") <= 0.9
    assert tops["wardrobe"] == 2.0 and tops["partition"] == 1.8 and tops["bookcase"] == 1.9
    assert occluders.furniture[:len(room.furniture)] == room.furniture
    assert occluders.target_waits_s == 1.0 and room.target_waits_s is None  # the unseen scenes' user, who waits
    env = gym.make("UCEVT-FlexibleRoom-v0", scene="flexible_room_occluders")
    env.reset(seed=0)
    assert env.unwrapped.spec_scene.name == "FlexibleRoomOccluders"
    env.close()
    with pytest.raises(ValueError, match=r"scene must be a SceneSpec or one of \[.*'flexible_room_occluders'.*\], "
                                         r"got 'flexible-room'"):
        gym.make("UCEVT-FlexibleRoom-v0", scene="flexible-room")


@pytest.mark.parametrize("env_id", UNSEEN)
def test_default_layout_is_fixed_and_layout_seed_varies_it(env_id):
    a, wa = _world(env_id)
    pieces, light = list(wa.scene.pieces), dict(wa.scene.light)
    a.reset(seed=5)
    assert wa.scene.pieces == pieces and wa.scene.light == light  # the benchmark map: same for every episode
    b, wb = _world(env_id, layout_seed=1)
    assert wb.scene.pieces != pieces or wb.scene.light != light
    a.close()
    b.close()


@pytest.mark.parametrize("env_id", UNSEEN)
@pytest.mark.parametrize("layout_seed", [0, 1])
def test_the_tracker_can_go_wherever_the_target_goes(env_id, layout_seed):
    env, world = _world(env_id, layout_seed=layout_seed)
    tracker_free = ~world.tracker_blocked
    _, regions = ndimage.label(tracker_free, structure=np.ones((3, 3)))
    assert regions == 1, "the tracker's free cells must form one region"
    # Every cell the target may walk lies within 2 cells (0.4 m) of a cell the tracker may drive.
    target_only = world.planner.free & ~ndimage.binary_dilation(tracker_free, iterations=2)
    assert not target_only.any(), f"target-only passages at cells {np.argwhere(target_only)[:5].tolist()}"
    assert world.planner.free.mean() > 0.3
    env.close()


def test_scenes_differ_in_what_matters():
    """Short oracle runs (one 200-step episode per scene); the full table is scripts/scene_table.py's."""
    rows = {}
    for env_id in env_ids():
        env = gym.make(env_id, target_speed_mps=1.0, max_steps=200)
        agent, hidden, steps = StatePIDOracle(), 0, 0
        for seed in (1000,):
            obs, info = env.reset(seed=seed)
            agent.reset(seed)
            done = False
            while not done:
                obs, _r, term, trunc, info = env.step(agent.act(obs, info))
                hidden, steps, done = hidden + (not info["target_visible"]), steps + 1, term or trunc
        world = env.unwrapped.world
        grid = world.scene.grid
        rows[env_id] = (hidden / steps, elevation_levels(grid.height_m, world.planner.free),
                        float(grid.blocked[1:-1, 1:-1].mean()))
        env.close()
    print("\n| scene | hidden % | levels | cover % |\n|---|---:|---:|---:|")
    for env_id, (h, levels, cover) in rows.items():
        print(f"| {env_id} | {100 * h:.1f} | {levels} | {100 * cover:.1f} |")
    room = rows["UCEVT-FlexibleRoom-v0"]
    assert all(rows[e][1] >= 3 for e in MULTI_LEVEL) and rows["UCEVT-Suburb-v0"][1] >= 2
    assert all(rows[e][2] > room[2] for e in UNSEEN), "every unseen scene is more cluttered than the training room"
    assert max(rows[e][0] for e in UNSEEN) > room[0]


def test_cars_move_in_suburb_and_are_vehicles_in_the_mask():
    env, world = _world("UCEVT-Suburb-v0")
    traffic = world.scene.traffic
    start = [(c.x, c.y) for c in traffic.cars]
    assert all(world.scene.body_category[c.body] == categories.VEHICLE for c in traffic.cars)
    for _ in range(20):
        env.step(np.zeros(2, np.float32))
    moved = [np.hypot(c.x - x, c.y - y) for c, (x, y) in zip(traffic.cars, start)]
    assert max(moved) > 3.0  # 2 s at 3-5 m/s, unless waiting for someone
    env.close()
