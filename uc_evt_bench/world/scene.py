"""Scenes as data: a frozen description loaded from ``envs_assets/scenes/*.json`` and a short builder."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pybullet as p
from scipy import ndimage

from uc_evt_bench.assets import ASSETS
from uc_evt_bench.world import categories
from uc_evt_bench.world.navigation import OccupancyGrid, rasterise_box
from uc_evt_bench.world.terrain import TerrainPiece, build_terrain, cliff_band
from uc_evt_bench.world.vehicles import Car, Lane, Traffic

SCENES_DIR = ASSETS / "scenes"  # the benchmark's scenes, each registered as UCEVT-<name>-v0
TRAINING_SCENES_DIR = ASSETS / "training_scenes"  # scenes for collecting data only: not registered, never scored
TEXTURES_DIR = ASSETS / "textures"
_WALL_T = 0.2  # wall thickness [m]
_GAP_M = 1.2  # least free gap between random pieces [m]
_OVERHEAD_M = 2.0  # parts whose bottom is higher than this above their base (lintels, canopies, beams) do not block
_MAX_PARTS = 16  # PyBullet's limit on the boxes of one compound visual shape


def scene_file(name: str) -> Path:
    """The file of the scene called ``name``: a benchmark scene, else a training-only one."""
    for folder in (SCENES_DIR, TRAINING_SCENES_DIR):
        if (folder / f"{name}.json").is_file():
            return folder / f"{name}.json"
    known = sorted(p.stem for folder in (SCENES_DIR, TRAINING_SCENES_DIR) for p in folder.glob("*.json"))
    raise ValueError(f"scene must be a SceneSpec or one of {known}, got {name!r}")


@dataclass(frozen=True)
class FurnitureKind:
    """A piece of furniture: boxes ``(dx, dy, z, hx, hy, hz)`` in its own frame [m]."""

    kind: str
    category: str
    parts: tuple[tuple[float, ...], ...]
    rgb: tuple[tuple[float, float, float], ...] = ()  # colours to draw from; empty: the scene's object_rgb


# How the target and the other people behave, as SceneSpec fields: "walks-on" is FlexibleRoom's (the paper's
# target walks its route whatever the tracker does), "keeps-follower" the nine unseen scenes' user who waits for
# and paces their follower (their files name it as "user"). A training run may collect FlexibleRoom's data with
# either (docs/agap.md).
USER_MODELS = {
    "walks-on": {"people_clearance_m": 0.25, "target_waits_s": None, "target_lead_m": None, "people_give_way_s": None},
    "keeps-follower": {"people_clearance_m": 0.3, "target_waits_s": 1.0, "target_lead_m": 2.5,
                       "people_give_way_s": 1.0},
}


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
    static: tuple[dict, ...]  # fixed pieces: {"kind", "x", "y", "yaw_deg"}; optional "nx", "dx", "ny", "dy" (a
    # row or grid of copies), "kind" as a list (drawn per copy), "skip" (chance a copy is left out), "jitter_m"
    terrain: tuple[TerrainPiece, ...] = ()  # platforms, stairs, ramps and floor patches, built in order
    terrain_rgb: tuple[tuple[float, float, float], ...] = ()  # their colours; empty: the scene's wall_rgb
    vehicles: tuple[Lane, ...] = ()  # lanes of moving cars
    random_kinds: tuple[str, ...] = ()  # kinds the random layout draws from; empty: all
    clear_m: float = 0.6  # least gap between a random piece and any fixed obstacle [m]
    floor_margin_m: float = 1.0  # how far the floor reaches past the scene's edge [m]
    wall_segment_m: float = 0.0  # draw perimeter walls in pieces at most this long (0: whole); long thin boxes
    # are the renderer's costliest, their triangles' bounding boxes span the image
    textures: tuple[str, ...] = ()  # grey patterns in envs_assets/textures tinted onto floor and walls; empty: none
    people_clearance_m: float = 0.25  # people plan over cells where a disc this wide fits (0.3: where the tracker fits)
    target_waits_s: float | None = None  # once out of the tracker's sight this long, the target stands still until it
    # is seen again (a user who waits for their follower); None: it walks on
    target_lead_m: float | None = None  # while farther than this from the tracker, the target walks no faster than its
    # nominal speed (its fast segments would leave behind for good a tracker whose top speed that is); None: no limit
    people_give_way_s: float | None = None  # a person the tracker stands in the way of waits this long, then takes a
    # way that leads away from it (in a lane too narrow to pass, both would otherwise wait for good); None: they wait
    # the walk's give_up_s (2 s), then take any way

    def with_user(self, user: str | None) -> "SceneSpec":
        """This scene with the people's behaviour of ``USER_MODELS[user]`` (None: the scene's own)."""
        if user is None:
            return self
        if user not in USER_MODELS:
            raise ValueError(f"user must be None or one of {sorted(USER_MODELS)}, got {user!r}")
        return replace(self, **USER_MODELS[user])

    @classmethod
    def load(cls, path: str | Path) -> "SceneSpec":
        """A scene file: the fields above, and optionally ``"user"`` (a ``USER_MODELS`` name) for the people's."""
        raw = json.loads(Path(path).read_text())
        user = raw.pop("user", None)
        if user is not None and set(raw) & set(USER_MODELS["walks-on"]):
            raise ValueError(f"{path}: give either \"user\" or the people's fields {sorted(USER_MODELS['walks-on'])}, "
                             "not both")
        tup = lambda rows: tuple(tuple(r) for r in rows)  # noqa: E731
        kinds = tuple(FurnitureKind(f["kind"], f["category"], tuple(tuple(map(float, q)) for q in f["parts"]),
                                    tup(f.get("rgb", ()))) for f in raw.pop("furniture"))
        for k in kinds:
            if len(k.parts) > _MAX_PARTS or k.category not in categories.BY_NAME:
                raise ValueError(f"furniture {k.kind!r}: at most {_MAX_PARTS} parts and a known category")
        return cls(furniture=kinds, size_m=tuple(raw.pop("size_m")), floor_rgb=tup(raw.pop("floor_rgb")),
                   wall_rgb=tup(raw.pop("wall_rgb")), object_rgb=tup(raw.pop("object_rgb")),
                   furniture_count=tuple(raw.pop("furniture_count")), static=tuple(raw.pop("static")),
                   terrain=tuple(TerrainPiece.from_dict(t) for t in raw.pop("terrain", ())),
                   terrain_rgb=tup(raw.pop("terrain_rgb", ())), random_kinds=tuple(raw.pop("random_kinds", ())),
                   vehicles=tuple(Lane.from_dict(v) for v in raw.pop("vehicles", ())),
                   textures=tuple(raw.pop("textures", ())), **raw).with_user(user)


@dataclass
class BuiltScene:
    """What the builder made: bodies with their mask categories, the grid and the lighting."""

    body_category: dict[int, int]
    grid: OccupancyGrid
    light: dict  # keyword arguments for getCameraImage's lighting
    pieces: list[tuple[str, float, float, float]]  # (kind, x, y, yaw) of placed furniture, for maps
    traffic: Traffic | None = None  # the moving cars, if the scene has lanes


def build_scene(client: int, spec: SceneSpec, rng: np.random.Generator) -> BuiltScene:
    """Create the scene's bodies in ``client``; ``rng`` draws layout, colours and lighting."""
    sx, sy = spec.size_m
    res = spec.grid_resolution_m
    n = (int(round(sx / res)), int(round(sy / res)))
    grid = OccupancyGrid(origin_m=(-sx / 2, -sy / 2), resolution_m=res, blocked=np.zeros(n, bool),
                         height_m=np.zeros(n, np.float32))
    cat = {}
    pick = lambda rows: list(rows[rng.integers(len(rows))]) + [1.0]  # noqa: E731
    m = spec.floor_margin_m
    floor = _box(client, (0, 0, -0.05), (sx / 2 + m, sy / 2 + m, 0.05), 0.0, [pick(spec.floor_rgb)])
    cat[floor] = categories.BACKGROUND
    walls = []
    if spec.enclosed:
        wall_rgb = pick(spec.wall_rgb)
        h = spec.wall_height_m / 2
        for cx, cy, hx, hy in ((0, sy / 2, sx / 2 + _WALL_T, _WALL_T / 2), (0, -sy / 2, sx / 2 + _WALL_T, _WALL_T / 2),
                               (sx / 2, 0, _WALL_T / 2, sy / 2), (-sx / 2, 0, _WALL_T / 2, sy / 2)):
            for px, py, qx, qy in _segments(cx, cy, hx, hy, spec.wall_segment_m):
                walls.append(_box(client, (px, py, h), (qx, qy, h), 0.0, [wall_rgb]))
                cat[walls[-1]] = categories.WALL
            rasterise_box(grid, (cx, cy), (hx, hy), 0.0)
    if spec.textures:  # one grey pattern for the floor, one for the walls, tinted by their colours
        for bodies in ([floor], walls):
            name = spec.textures[int(rng.integers(len(spec.textures)))]
            texture = p.loadTexture(str(TEXTURES_DIR / f"{name}.png"), physicsClientId=client)
            for body in bodies:
                p.changeVisualShape(body, -1, textureUniqueId=texture, physicsClientId=client)
    grid.blocked[[0, -1], :] = True  # the scene's edge is never walkable
    grid.blocked[:, [0, -1]] = True

    keep_clear = np.zeros(grid.shape, bool)  # where random pieces may not stand: slopes and lanes
    if spec.terrain:
        colours = [pick(t.rgb or spec.terrain_rgb or spec.wall_rgb) for t in spec.terrain]
        bodies, sloped = build_terrain(client, spec.terrain, colours, grid)
        cat.update(bodies)
        grid.blocked |= cliff_band(grid)
        keep_clear |= ndimage.binary_dilation(sloped, iterations=int(round(1.5 / res)))

    kinds = {k.kind: k for k in spec.furniture}
    for lane in spec.vehicles:
        keep_clear |= lane.corridor(grid, max(kinds[k].parts[0][4] for k in lane.kinds) + 1.0)
    static = _static_pieces(spec, rng)
    _place(client, spec, grid, kinds, static, pick, cat)  # fixed pieces first: random ones keep clear of them
    pieces = static + _random_layout(spec, grid, rng, kinds, keep_clear)
    _place(client, spec, grid, kinds, pieces[len(static):], pick, cat)

    traffic = _traffic(client, spec, grid, kinds, pick, rng, cat) if spec.vehicles else None
    lit = spec.lighting
    elev, azim = math.radians(rng.uniform(*lit["elevation_deg"])), rng.uniform(0, 2 * math.pi)
    light = dict(lightDirection=[math.cos(elev) * math.cos(azim), math.cos(elev) * math.sin(azim), math.sin(elev)],
                 lightAmbientCoeff=float(rng.uniform(*lit["ambient"])),
                 lightDiffuseCoeff=float(rng.uniform(*lit["diffuse"])),
                 lightSpecularCoeff=float(rng.uniform(*lit["specular"])) if "specular" in lit else 0.05, shadow=0)
    return BuiltScene(body_category=cat, grid=grid, light=light, pieces=pieces, traffic=traffic)


def _place(client, spec: SceneSpec, grid: OccupancyGrid, kinds, pieces, pick, cat) -> None:
    """Create the pieces' bodies standing on the ground and mark their footprints (overhead parts and floor marks
    of category "background" excepted)."""
    for kind, x, y, yaw in pieces:
        fk = kinds[kind]
        body = _compound(client, fk.parts, (x, y, grid.ground(x, y)), yaw, pick(fk.rgb or spec.object_rgb))
        cat[body] = categories.BY_NAME[fk.category]
        c, s = math.cos(yaw), math.sin(yaw)
        for dx, dy, z, hx, hy, hz in fk.parts:
            if z - hz < _OVERHEAD_M and fk.category != "background":
                rasterise_box(grid, (x + c * dx - s * dy, y + s * dx + c * dy), (hx, hy), yaw)


def _segments(cx, cy, hx, hy, most_m):
    """A wall box (centre, half extents) cut along its long side into equal pieces at most ``most_m`` long."""
    n = max(1, math.ceil(2 * max(hx, hy) / most_m)) if most_m > 0 else 1
    if hx >= hy:
        return [(cx - hx + (2 * k + 1) * hx / n, cy, hx / n, hy) for k in range(n)]
    return [(cx, cy - hy + (2 * k + 1) * hy / n, hx, hy / n) for k in range(n)]


def _static_pieces(spec: SceneSpec, rng) -> list:
    """The fixed pieces, rows and grids of copies expanded; a list of kinds, ``skip`` and ``jitter_m`` draw from rng."""
    placed = []
    for s in spec.static:
        for i in range(int(s.get("nx", 1))):
            for j in range(int(s.get("ny", 1))):
                if "skip" in s and rng.random() < s["skip"]:
                    continue
                kind = s["kind"] if isinstance(s["kind"], str) else s["kind"][int(rng.integers(len(s["kind"])))]
                x, y = float(s["x"]) + i * s.get("dx", 0.0), float(s["y"]) + j * s.get("dy", 0.0)
                if "jitter_m" in s:
                    x, y = (x + rng.uniform(-s["jitter_m"], s["jitter_m"]),
                            y + rng.uniform(-s["jitter_m"], s["jitter_m"]))
                placed.append((kind, x, y, math.radians(s.get("yaw_deg", 0.0))))
    return placed


def _traffic(client, spec: SceneSpec, grid, kinds, pick, rng, cat) -> Traffic:
    cars = []
    for k, lane in enumerate(spec.vehicles):
        for _ in range(lane.count):
            fk = kinds[lane.kinds[int(rng.integers(len(lane.kinds)))]]
            body = _compound(client, fk.parts, (0.0, 0.0, -20.0), 0.0, pick(fk.rgb or spec.object_rgb))
            cat[body] = categories.VEHICLE
            half = (max(abs(q[0]) + q[3] for q in fk.parts), max(abs(q[1]) + q[4] for q in fk.parts))
            cars.append(Car(body, k, 0.0, float(rng.uniform(*lane.speed_mps)), half))
    return Traffic(client, grid, spec.vehicles, cars)


def _random_layout(spec: SceneSpec, grid: OccupancyGrid, rng, kinds, keep_clear) -> list:
    """Place furniture at random spots at least 1.2 m apart and ``clear_m`` from fixed obstacles, on flat ground."""
    count = int(rng.integers(spec.furniture_count[0], spec.furniture_count[1] + 1))
    sx, sy = spec.size_m
    placed, footprint = [], np.zeros(grid.shape, bool)
    names = sorted(spec.random_kinds or kinds)
    for _ in range(count * 20):
        if len(placed) == count:
            break
        kind = names[rng.integers(len(names))]
        x, y = rng.uniform(-sx / 2 + 1.5, sx / 2 - 1.5), rng.uniform(-sy / 2 + 1.5, sy / 2 - 1.5)
        yaw = math.pi / 2 * int(rng.integers(4))
        mine, clear = np.zeros(grid.shape, bool), np.zeros(grid.shape, bool)
        c, s = math.cos(yaw), math.sin(yaw)
        for dx, dy, _z, hx, hy, _hz in kinds[kind].parts:
            centre = (x + c * dx - s * dy, y + s * dx + c * dy)
            rasterise_box(grid, centre, (hx + _GAP_M / 2, hy + _GAP_M / 2), yaw, mark=mine)
            rasterise_box(grid, centre, (hx + spec.clear_m, hy + spec.clear_m), yaw, mark=clear)
        if ((mine & footprint).any() or (clear & (grid.blocked | keep_clear)).any()
                or np.ptp(grid.height_m[clear]) > 0.01):
            continue
        footprint |= mine
        placed.append((kind, x, y, yaw))
    return placed


def _box(client, pos, half, yaw, rgba):
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba[0], physicsClientId=client)
    return p.createMultiBody(0, -1, vis, pos, [0, 0, math.sin(yaw / 2), math.cos(yaw / 2)], physicsClientId=client)


def _compound(client, parts, xyz, yaw, rgba):
    vis = p.createVisualShapeArray(shapeTypes=[p.GEOM_BOX] * len(parts),
                                   halfExtents=[q[3:6] for q in parts],
                                   visualFramePositions=[q[0:3] for q in parts],
                                   rgbaColors=[rgba] * len(parts), physicsClientId=client)
    return p.createMultiBody(0, -1, vis, list(xyz), [0, 0, math.sin(yaw / 2), math.cos(yaw / 2)],
                             physicsClientId=client)
