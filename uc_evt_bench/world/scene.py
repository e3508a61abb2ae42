"""Scenes as data: a frozen description loaded from ``envs_assets/scenes/*.json`` and a short builder."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p

from uc_evt_bench.assets import ASSETS
from uc_evt_bench.world import categories
from uc_evt_bench.world.navigation import OccupancyGrid, rasterise_box

SCENES_DIR = ASSETS / "scenes"
_WALL_T = 0.2  # wall thickness [m]
_GAP_M = 1.2  # least free gap between random pieces [m]


@dataclass(frozen=True)
class FurnitureKind:
    """A piece of furniture: boxes ``(dx, dy, z, hx, hy, hz)`` in its own frame [m]."""

    kind: str
    category: str
    parts: tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class SceneSpec:
    """The declarative description of one scene (see envs_assets/scenes/flexible_room.json)."""

    name: str
    split: str  # "train" or "unseen": the benchmark split this scene belongs to
    description: str
    size_m: tuple[float, float]  # extent in x and y, centred on the origin [m]
    enclosed: bool  # perimeter walls
    wall_height_m: float
    grid_resolution_m: float
    distractors: int  # default number of other pedestrians
    randomise_by_default: bool  # redraw layout, colours and lighting every episode
    floor_rgb: tuple[tuple[float, float, float], ...]
    wall_rgb: tuple[tuple[float, float, float], ...]
    object_rgb: tuple[tuple[float, float, float], ...]
    lighting: dict  # ranges: ambient, diffuse coefficients; light elevation [deg]
    furniture_count: tuple[int, int]  # inclusive range of randomly placed pieces
    furniture: tuple[FurnitureKind, ...]
    static: tuple[dict, ...]  # fixed pieces: {"kind", "x", "y", "yaw_deg"}

    @classmethod
    def load(cls, path: str | Path) -> "SceneSpec":
        raw = json.loads(Path(path).read_text())
        kinds = tuple(FurnitureKind(f["kind"], f["category"], tuple(tuple(map(float, q)) for q in f["parts"]))
                      for f in raw.pop("furniture"))
        tup = lambda rows: tuple(tuple(r) for r in rows)  # noqa: E731
        return cls(furniture=kinds, size_m=tuple(raw.pop("size_m")), floor_rgb=tup(raw.pop("floor_rgb")),
                   wall_rgb=tup(raw.pop("wall_rgb")), object_rgb=tup(raw.pop("object_rgb")),
                   furniture_count=tuple(raw.pop("furniture_count")), static=tuple(raw.pop("static")), **raw)


@dataclass
class BuiltScene:
    """What the builder made: bodies with their mask categories, the grid and the lighting."""

    body_category: dict[int, int]
    grid: OccupancyGrid
    light: dict  # keyword arguments for getCameraImage's lighting
    pieces: list[tuple[str, float, float, float]]  # (kind, x, y, yaw) of placed furniture, for maps


def build_scene(client: int, spec: SceneSpec, rng: np.random.Generator) -> BuiltScene:
    """Create the scene's bodies in ``client``; ``rng`` draws layout, colours and lighting."""
    sx, sy = spec.size_m
    res = spec.grid_resolution_m
    n = (int(round(sx / res)), int(round(sy / res)))
    grid = OccupancyGrid(origin_m=(-sx / 2, -sy / 2), resolution_m=res, blocked=np.zeros(n, bool),
                         height_m=np.zeros(n, np.float32))
    cat = {}
    pick = lambda rows: list(rows[rng.integers(len(rows))]) + [1.0]  # noqa: E731
    cat[_box(client, (0, 0, -0.05), (sx / 2 + 1, sy / 2 + 1, 0.05), 0.0, [pick(spec.floor_rgb)])] = categories.BACKGROUND
    if spec.enclosed:
        wall_rgb = pick(spec.wall_rgb)
        h = spec.wall_height_m / 2
        for cx, cy, hx, hy in ((0, sy / 2, sx / 2 + _WALL_T, _WALL_T / 2), (0, -sy / 2, sx / 2 + _WALL_T, _WALL_T / 2),
                               (sx / 2, 0, _WALL_T / 2, sy / 2), (-sx / 2, 0, _WALL_T / 2, sy / 2)):
            cat[_box(client, (cx, cy, h), (hx, hy, h), 0.0, [wall_rgb])] = categories.WALL
            rasterise_box(grid, (cx, cy), (hx, hy), 0.0)
    grid.blocked[[0, -1], :] = True  # the scene's edge is never walkable
    grid.blocked[:, [0, -1]] = True

    kinds = {k.kind: k for k in spec.furniture}
    pieces = [(s["kind"], float(s["x"]), float(s["y"]), math.radians(s.get("yaw_deg", 0.0))) for s in spec.static]
    pieces += _random_layout(spec, grid, rng, kinds)
    for kind, x, y, yaw in pieces:
        fk = kinds[kind]
        rgb = pick(spec.object_rgb)
        body = _compound(client, fk.parts, (x, y), yaw, rgb)
        cat[body] = categories.BY_NAME[fk.category]
        for dx, dy, _z, hx, hy, _hz in fk.parts:
            c, s = math.cos(yaw), math.sin(yaw)
            rasterise_box(grid, (x + c * dx - s * dy, y + s * dx + c * dy), (hx, hy), yaw)

    lit = spec.lighting
    elev, azim = math.radians(rng.uniform(*lit["elevation_deg"])), rng.uniform(0, 2 * math.pi)
    light = dict(lightDirection=[math.cos(elev) * math.cos(azim), math.cos(elev) * math.sin(azim), math.sin(elev)],
                 lightAmbientCoeff=float(rng.uniform(*lit["ambient"])), lightDiffuseCoeff=float(rng.uniform(*lit["diffuse"])),
                 lightSpecularCoeff=0.05, shadow=0)
    return BuiltScene(body_category=cat, grid=grid, light=light, pieces=pieces)


def _random_layout(spec: SceneSpec, grid: OccupancyGrid, rng, kinds) -> list:
    """Place furniture at random spots at least 1.2 m apart and 0.6 m from the walls, so every gap is walkable."""
    count = int(rng.integers(spec.furniture_count[0], spec.furniture_count[1] + 1))
    sx, sy = spec.size_m
    placed, footprint = [], np.zeros(grid.shape, bool)
    names = sorted(kinds)
    for _ in range(count * 20):
        if len(placed) == count:
            break
        kind = names[rng.integers(len(names))]
        x, y = rng.uniform(-sx / 2 + 1.5, sx / 2 - 1.5), rng.uniform(-sy / 2 + 1.5, sy / 2 - 1.5)
        yaw = math.pi / 2 * int(rng.integers(4))
        mine = np.zeros(grid.shape, bool)
        c, s = math.cos(yaw), math.sin(yaw)
        for dx, dy, _z, hx, hy, _hz in kinds[kind].parts:
            rasterise_box(grid, (x + c * dx - s * dy, y + s * dx + c * dy), (hx + _GAP_M / 2, hy + _GAP_M / 2), yaw, mark=mine)
        if (mine & footprint).any() or (mine & grid.blocked).any():
            continue
        footprint |= mine
        placed.append((kind, x, y, yaw))
    return placed


def _box(client, pos, half, yaw, rgba):
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba[0], physicsClientId=client)
    return p.createMultiBody(0, -1, vis, pos, [0, 0, math.sin(yaw / 2), math.cos(yaw / 2)], physicsClientId=client)


def _compound(client, parts, xy, yaw, rgba):
    vis = p.createVisualShapeArray(shapeTypes=[p.GEOM_BOX] * len(parts),
                                   halfExtents=[q[3:6] for q in parts],
                                   visualFramePositions=[q[0:3] for q in parts],
                                   rgbaColors=[rgba] * len(parts), physicsClientId=client)
    return p.createMultiBody(0, -1, vis, [xy[0], xy[1], 0.0], [0, 0, math.sin(yaw / 2), math.cos(yaw / 2)],
                             physicsClientId=client)
