"""The simulated world: one PyBullet client holding a scene, the tracker, the target and the distractors.

It answers named questions (where is the target relative to the tracker,
what does the camera see) and knows nothing of instructions or rewards.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from uc_evt_bench.geometry import CAMERA_HEIGHT_M
from uc_evt_bench.world import categories
from uc_evt_bench.world.camera import Camera, MaskPainter, zbuffer_to_depth
from uc_evt_bench.world.humanoid import (HumanoidVariant, humanoid_shapes, load_variants, pose_humanoid,
                                         spawn_humanoid, stride_length_m)
from uc_evt_bench.world.navigation import PathPlanner
from uc_evt_bench.world.scene import BuiltScene, SceneSpec, build_scene
from uc_evt_bench.world.tracker import TRACKER_RADIUS_M, Tracker
from uc_evt_bench.world.walker import Walker

START_RHO_CM = (250.0, 450.0)  # the target starts inside the tracker's view, at this distance ...
START_THETA_DEG = (-25.0, 25.0)  # ... and bearing


@dataclass
class Person:
    """A humanoid body and the walker that moves it."""

    body: int
    variant: HumanoidVariant
    walker: Walker


@dataclass
class Frame:
    """One camera image: RGB, the coloured mask, the raw buffers and the target's box."""

    rgb: np.ndarray
    mask: np.ndarray
    zbuf: np.ndarray
    seg: np.ndarray  # body id per pixel (-1: none)
    target_bbox: tuple[float, float, float, float] | None
    target_pixels: int

    @property
    def depth(self) -> np.ndarray:
        """Metres along the optical axis (computed on demand: most agents do not use it)."""
        return zbuffer_to_depth(self.zbuf)


class World:
    """PyBullet world of one scene; ``reset`` builds an episode, ``step`` advances it by ``dt`` seconds."""

    def __init__(self, spec: SceneSpec, obs_size: int, dt: float = 0.1):
        self.spec, self.dt = spec, dt
        self.client = p.connect(p.DIRECT)
        self.camera = Camera(self.client, obs_size)
        self.variants = load_variants()
        self.scene: BuiltScene | None = None

    def reset(self, rng: np.random.Generator, layout_rng: np.random.Generator, distractors: int,
              target_speed_mps: float, distractor_speed_mps: tuple[float, float]) -> None:
        """Build a fresh episode: layout from ``layout_rng``, everything else from ``rng``."""
        p.resetSimulation(physicsClientId=self.client)  # frees last episode's bodies and shapes
        self.scene = build_scene(self.client, self.spec, layout_rng)
        grid = self.scene.grid
        self.planner = PathPlanner(grid, self.spec.people_clearance_m)
        self.tracker_blocked = grid.inflated(TRACKER_RADIUS_M) | ~self.planner.free

        order = rng.permutation(len(self.variants))
        if distractors + 1 > len(order):
            raise ValueError(f"distractors must be at most {len(order) - 1} (one appearance each), got {distractors}")
        self.tracker, target_xy = self._place_tracker_and_target(rng)
        self.people: list[Person] = []
        for k in range(distractors + 1):
            variant = self.variants[order[k]]
            if k == 0:
                xy, speed = target_xy, target_speed_mps
            else:
                xy = self.planner.random_free_point(rng, keep_out=self._near_tracker)
                speed = float(rng.uniform(*distractor_speed_mps))
            walker = Walker(x=xy[0], y=xy[1], yaw=float(rng.uniform(-math.pi, math.pi)), nominal_speed_mps=speed,
                            stride_m=stride_length_m(variant), gives_way_s=self.spec.people_give_way_s)
            body = spawn_humanoid(self.client, humanoid_shapes(self.client, variant))
            self.people.append(Person(body, variant, walker))
        body_category = dict(self.scene.body_category)
        body_category.update({person.body: categories.PERSON for person in self.people[1:]})
        body_category[self.people[0].body] = categories.TARGET
        self.painter = MaskPainter(body_category, self.people[0].body)
        self._pose_people()
        self.road = None
        if self.scene.traffic is not None:  # cars start away from everyone
            everyone = [(q.walker.x, q.walker.y) for q in self.people] + [(self.tracker.x, self.tracker.y)]
            self.scene.traffic.start(rng, everyone)
            self.road = self.scene.traffic.road()

    @property
    def target(self) -> Person:
        return self.people[0]

    def step(self, linear_mps: float, right_turn_dps: float, rng: np.random.Generator,
             target_waits: bool = False, target_paces: bool = False) -> None:
        """Move the tracker by the command, then every person by one period of their walk (the target stands still
        while ``target_waits``, except on a road: a car would wait for it, and the tracker behind the car; while
        ``target_paces`` it walks no faster than its nominal speed)."""
        w = self.target.walker
        w.holding = target_waits and (self.road is None or not self.road[self.scene.grid.cell(w.x, w.y)])
        w.factor_cap = 1.0 if target_paces else None
        xy = [(q.walker.x, q.walker.y) for q in self.people]
        traffic = self.scene.traffic
        blocked = self.tracker_blocked
        if traffic is not None:
            cars = traffic.footprint(TRACKER_RADIUS_M)
            # A car that came onto the tracker (turning a corner of its lane) must not pin it: it drives out.
            if not cars[self.scene.grid.cell(self.tracker.x, self.tracker.y)]:
                blocked = blocked | cars
        self.tracker.drive(linear_mps, right_turn_dps, self.dt, self.scene.grid, blocked, xy)
        tracker_xy = (self.tracker.x, self.tracker.y)
        for person in self.people:
            person.walker.step(self.dt, self.planner, rng, tracker_xy)
        self._pose_people()
        if traffic is not None:  # cars wait for whoever is in front of them
            traffic.step(self.dt, [(q.walker.x, q.walker.y) for q in self.people], tracker_xy)

    def target_polar(self) -> tuple[float, float]:
        """(rho_cm, theta_deg): horizontal distance and bearing of the target, positive theta to the right."""
        w, t = self.target.walker, self.tracker
        dx, dy = w.x - t.x, w.y - t.y
        bearing = math.atan2(dy, dx) - t.yaw
        bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
        return math.hypot(dx, dy) * 100.0, -math.degrees(bearing)

    def render(self, size: int | None = None) -> Frame:
        """The first-person view of the tracker's camera."""
        t = self.tracker
        eye = (t.x, t.y, self.scene.grid.ground(t.x, t.y) + CAMERA_HEIGHT_M)
        rgb, zbuf, seg = self.camera.render(eye, t.yaw, self.scene.light, size)
        box, pixels = self.painter.target(seg)
        return Frame(rgb, self.painter.paint(seg), zbuf, seg, box, pixels)

    def close(self) -> None:
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    def _pose_people(self) -> None:
        ground = self.scene.grid.ground
        for person in self.people:
            w = person.walker
            pose_humanoid(self.client, person.body, person.variant, w.x, w.y, ground(w.x, w.y), w.yaw, w.phase,
                          w.speed_mps)

    def _near_tracker(self, x: float, y: float) -> bool:
        return math.hypot(x - self.tracker.x, y - self.tracker.y) < 2.0

    def _place_tracker_and_target(self, rng: np.random.Generator):
        """A free tracker pose with the target at a free spot in its view, in line of sight."""
        grid, free = self.scene.grid, self.planner.free
        tracker_free = ~self.tracker_blocked
        for _ in range(500):
            tx, ty = self.planner.random_free_point(rng)
            if not tracker_free[grid.cell(tx, ty)]:
                continue
            yaw = float(rng.uniform(-math.pi, math.pi))
            rho = float(rng.uniform(*START_RHO_CM)) / 100.0
            bearing = yaw - math.radians(float(rng.uniform(*START_THETA_DEG)))
            gx, gy = tx + rho * math.cos(bearing), ty + rho * math.sin(bearing)
            cell = grid.cell(gx, gy)
            if grid.inside(*cell) and free[cell] and self.planner.line_is_walkable(grid.cell(tx, ty), cell):
                return Tracker(tx, ty, yaw), (gx, gy)
        raise RuntimeError(f"could not place the tracker and target in scene {self.spec.name!r}")
