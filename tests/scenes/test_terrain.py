"""Terrain pieces: the heights they write into the grid, cliff bands and elevation levels (hand-worked numbers)."""

import math

import numpy as np
import pybullet as p
import pytest

from uc_evt_bench.world.navigation import OccupancyGrid
from uc_evt_bench.world.terrain import TerrainPiece, build_terrain, cliff_band, elevation_levels


@pytest.fixture
def client():
    c = p.connect(p.DIRECT)
    yield c
    p.disconnect(c)


def _grid(size_m=10.0, res=0.2):
    n = int(size_m / res)
    return OccupancyGrid((-size_m / 2, -size_m / 2), res, np.zeros((n, n), bool), np.zeros((n, n), np.float32))


def _build(client, grid, *raw):
    pieces = [TerrainPiece.from_dict(r) for r in raw]
    return build_terrain(client, pieces, [[0.5, 0.5, 0.5, 1.0]] * len(pieces), grid)


def test_stairs_rise_linearly_along_their_axis(client):
    grid = _grid()
    # 0 -> 1.2 m over y in [-2, 2]: 0.3 m of height per metre; cell centres at y = -1.9, -1.7, ...
    bodies, sloped = _build(client, grid, {"type": "stairs", "x": 0, "y": 0, "hx": 1, "hy": 2, "top_m": 1.2,
                                           "axis": "+y"})
    assert len(bodies) == 4  # ceil(1.2 / 0.3) drawn steps
    assert grid.ground(0.0, -1.9) == pytest.approx(0.03, abs=1e-5)
    assert grid.ground(0.0, 0.1) == pytest.approx(0.63, abs=1e-5)
    assert grid.ground(0.0, 1.9) == pytest.approx(1.17, abs=1e-5)
    assert grid.ground(0.0, 2.1) == 0.0 and grid.ground(1.1, 0.0) == 0.0
    assert sloped[grid.cell(0.0, 0.0)] and not sloped[grid.cell(1.1, 0.0)]


def test_falling_axis_and_platform_base(client):
    grid = _grid()
    _build(client, grid, {"type": "platform", "x": 0, "y": 0, "hx": 5, "hy": 5, "top_m": 1.0},
           {"type": "ramp", "x": 0, "y": 0, "hx": 2, "hy": 1, "base_m": 1.0, "top_m": 2.0, "axis": "-x"})
    assert grid.ground(-1.9, 0.0) == pytest.approx(1.975, abs=1e-5)  # high end at -x
    assert grid.ground(1.9, 0.0) == pytest.approx(1.025, abs=1e-5)
    assert grid.ground(3.0, 3.0) == pytest.approx(1.0)


def test_ramp_slab_top_joins_its_two_ends(client):
    grid = _grid()
    bodies, _ = _build(client, grid, {"type": "ramp", "x": 0, "y": 0, "hx": 2, "hy": 1, "top_m": 1.0, "axis": "+x"})
    (body,) = bodies
    pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=client)
    half_len = math.hypot(4.0, 1.0) / 2
    for local, expect in (((half_len, 0, 0.05), (2.0, 1.0)), ((-half_len, 0, 0.05), (-2.0, 0.0))):
        world, _ = p.multiplyTransforms(pos, quat, local, (0, 0, 0, 1))
        assert (world[0], world[2]) == pytest.approx(expect, abs=1e-6)


def test_too_steep_or_unknown_pieces_are_refused():
    with pytest.raises(ValueError):
        TerrainPiece.from_dict({"type": "stairs", "x": 0, "y": 0, "hx": 1, "hy": 0.5, "top_m": 1.0, "axis": "+y"})
    with pytest.raises(ValueError):
        TerrainPiece.from_dict({"type": "cliff", "x": 0, "y": 0, "hx": 1, "hy": 1})


def test_cliff_band_is_two_cells_each_side_of_a_jump_and_absent_along_stairs(client):
    grid = _grid()
    _build(client, grid, {"type": "platform", "x": 2.5, "y": 0, "hx": 2.5, "hy": 5, "top_m": 1.0},
           {"type": "stairs", "x": -1, "y": 3, "hx": 1, "hy": 1.5, "top_m": 1.0, "axis": "+x"})
    band = cliff_band(grid)
    row = band[:, grid.cell(0.0, -3.0)[1]]  # across the platform edge at x = 0
    i0 = grid.cell(0.1, -3.0)[0]  # first platform cell
    assert row[i0 - 2:i0 + 2].all() and not row[i0 - 3] and not row[i0 + 2]
    assert not band[grid.cell(-1.0, 3.0)]  # the middle of the stairs is walkable


def test_elevation_levels_count_flat_heights_only():
    h = np.zeros((100, 100), np.float32)
    h[50:, :] = 1.2
    h[80:, 50:] = 2.4
    h[40:50, :] = np.linspace(0.0, 1.2, 10)[:, None]  # a slope: 10 heights with 1 % of the cells each
    assert elevation_levels(h, np.ones_like(h, bool)) == 3
