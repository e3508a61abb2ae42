"""The UC-EVT environment: it runs the world and the task in a fixed order (move → observe → reward → end)."""

from __future__ import annotations

import math
import numbers
from pathlib import Path
from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from uc_evt_bench.task import reward as rules
from uc_evt_bench.task.instructions import InstructionSpace, load_instructions
from uc_evt_bench.task.schedule import make_schedule
from uc_evt_bench.world.camera import FAR_M
from uc_evt_bench.world.humanoid import load_variants
from uc_evt_bench.world.scene import SceneSpec, scene_file
from uc_evt_bench.world.world import World

LINEAR_SCALE_MPS = 1.0  # action[0] = 1 drives forward at 100 cm/s
ANGULAR_SCALE_DPS = 30.0  # action[1] = 1 turns right at 30 deg/s
DT_S = 0.1  # control period: 10 Hz, the authors' 10-FPS time dilation
DEFAULT_TARGET_SPEED_MPS = (0.5, 1.0)  # drawn per episode unless fixed
DISTRACTOR_SPEED_MPS = (0.5, 1.2)
MAX_DISTRACTORS = len(load_variants()) - 1  # one appearance each, the target's included


def _is_int(value) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def _is_real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)) and math.isfinite(value)


def _speed_range(target_speed_mps) -> tuple[float, float]:
    """The ``target_speed_mps`` argument as the (low, high) range each episode's speed is drawn from."""
    if target_speed_mps is None:
        return DEFAULT_TARGET_SPEED_MPS
    pair = (target_speed_mps, target_speed_mps) if np.isscalar(target_speed_mps) else tuple(target_speed_mps)
    numbers_ok = len(pair) == 2 and all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in pair)
    if not (numbers_ok and 0.0 <= pair[0] <= pair[1] <= 5.0):
        raise ValueError("target_speed_mps must be a speed in [0, 5] m/s, a (low, high) range within it, or None, "
                         f"got {target_speed_mps!r}")
    return float(pair[0]), float(pair[1])


class UCEVTEnv(gym.Env):
    """User-Centric Embodied Visual Tracking: follow a walking person where a changing instruction says.

    ## Description
    A wheeled tracker with a first-person camera (1 m high, 90° horizontal
    field of view) follows a walking person through a PyBullet scene. A
    natural-language instruction says where the person should appear in the
    view: a horizontal distance rho* [cm] and a bearing theta* [deg], negative
    meaning left of the image centre (the paper's Table 4). The instruction
    switches ``n_switches`` times during the episode. Other pedestrians walk
    their own routes, occluding and crossing the target. The tracker is a
    disc of radius 0.3 m driven kinematically at 10 Hz; walls, furniture and
    people block it.

    ## Instruction space
    ``InstructionSpace``: the texts of the instruction table (default: the 42
    of Table 4, ``envs_assets/instructions/table4.json``). It samples a text,
    checks membership, and reproduces under a seed. Absolute instructions set
    (rho*, theta*); relative ones change the goal in force by (Δrho, Δtheta),
    kept within rho* ∈ [200, 600] cm, theta* ∈ [-25°, 25°]. In gymnasium's
    vector envs (``gym.make_vec``, sync or async) a batch of instructions is
    a tuple of texts; ``AsyncVectorEnv`` passes each as its row in the table.
    The space's "zero" (``FrameStackObservation(padding_type="zero")``) is
    the table's first text.

    ## Action space
    ``Box(-1, 1, (2,), float32)``: ``[0]`` linear velocity × 100 cm/s (forward
    positive), ``[1]`` angular velocity × 30 °/s (positive turns right).
    Values outside [-1, 1] are clipped; a NaN, an infinite value or a
    wrongly shaped action raises ``ValueError``.

    ## Observation space
    ``Dict`` with
    - ``"mask"``: ``Box(0, 255, (S, S, 3), uint8)``, the text-conditioned
      segmentation mask: target pixels exactly (255, 255, 255); other people,
      obstacles, walls and vehicles each a fixed non-white colour
      (``uc_evt_bench.world.categories.PALETTE``); floor and sky (0, 0, 0).
    - ``"instruction"``: the instruction in force (a text of the space).
    - ``"rgb"`` (if ``rgb=True``): ``Box(0, 255, (S, S, 3), uint8)``.
    - ``"depth"`` (if ``depth=True``): ``Box(0, 40, (S, S, 1), float32)``, metres along the optical axis.
    ``S`` is ``obs_size`` (default 64).

    ## Reward
    ``r = 1 - |rho - rho*| / 750 - |theta - theta*| / theta_max`` from the ground
    truth, not clipped; rho is the horizontal distance [cm] and theta the
    bearing of the target relative to the tracker's heading [deg];
    ``theta_max_deg`` defaults to the paper's 90 (the authors' code uses 45).
    The reward of a step uses the goal in force when the action was chosen;
    on a switch step the new goal applies from the next step.

    ## Starting state
    Layout, colours and lighting are drawn per episode when ``randomise`` is
    on, else fixed by ``layout_seed``. The tracker stands at a random free
    spot with the target 250–450 cm away within ±25° of its heading, in line
    of sight; distractors start at least 2 m from the tracker. Appearances
    are drawn without replacement from the 18 humanoid variants. The target's
    nominal speed is ``target_speed_mps``: a speed in m/s, or a ``(low, high)``
    range it is drawn from per episode ([0.5, 1.0] m/s if None);
    its actual speed varies ×0.8–1.2 in segments of 2–6 s, with pauses.
    In the nine unseen scenes the target is a user who keeps their follower
    (scene fields; FlexibleRoom, where the dataset was collected, has
    none): people walk only where the tracker fits
    (``people_clearance_m`` 0.3), and one whose way the tracker blocks waits
    ``people_give_way_s`` (1 s, else 2 s; the wait adds 0.1 s a step, and its
    rounding makes the 1 s wait 11 steps, the 2 s one 20) and then takes a way that leads
    away from it; once the target has been out of the
    tracker's sight for ``target_waits_s`` (1 s) it stands still until it is
    seen again, unless it stands on a road (a car would wait for it); and
    while it is more than ``target_lead_m`` (2.5 m) from the tracker it walks
    no faster than its nominal speed (a fast segment's ×1.2 would leave for
    good a tracker whose top speed, 1 m/s, is the nominal speed).

    ## Episode end
    - terminated, ``end_reason="lost"``: the target has not been visible for
      more than 50 consecutive steps (visible = target pixels in the mask,
      |theta| ≤ 45° and rho ≤ 750 cm);
    - terminated, ``end_reason="collision"``: rho < 100 cm with |theta| ≤ 45°;
    - truncated, ``end_reason="max_steps"``: after ``max_steps`` (500) steps
      (the env keeps its own horizon: the ids are registered without
      gymnasium's ``TimeLimit``, so ``gym.make(id, max_steps=600)`` runs 600).

    ``info`` every step: ``rho``, ``theta``, ``goal_rho``, ``goal_theta`` (the
    goal of the returned instruction), ``target_bbox`` (normalised cx, cy, w, h
    from the mask, or None), ``target_visible``, ``lost_steps``,
    ``instruction_switched``, ``end_reason`` (None while running), ``step``.
    ``reset`` adds ``schedule``: ``[(step, text, rho*, theta*), ...]``, ``target_speed_mps`` and
    ``target_attributes`` (the target's appearance words, e.g. ``("red shirt", "blue trousers", "man")``).

    ## Arguments
    ``scene`` (name in ``envs_assets/scenes``, or in ``envs_assets/training_scenes``
    for rooms that only collect data, or a ``SceneSpec``), ``obs_size``,
    ``rgb``, ``depth``, ``render_mode`` (None or "rgb_array"), ``instructions``
    (a table path or rows), ``n_switches`` (0–4 in the paper; default 4),
    ``relative_share`` (chance that a switch is relative; default 0, the
    paper's protocol), ``distractors`` (None: the scene's count),
    ``target_speed_mps``, ``randomise`` (None: the scene's default),
    ``layout_seed``, ``theta_max_deg``, ``max_steps``, ``user`` (None: the
    scene's people; "walks-on": FlexibleRoom's; "keeps-follower": the unseen
    scenes' user and people, ``uc_evt_bench.world.scene.USER_MODELS``).
    Unknown arguments raise ``TypeError``; a value out of its range raises
    ``ValueError`` naming the range: ``obs_size`` an int in [16, 1024],
    ``max_steps`` an int ≥ 1, ``n_switches`` an int in [0, max_steps) (each
    switch on its own step), ``distractors`` an int in [0, 17] (one appearance
    each), ``theta_max_deg`` in (0, 180], ``layout_seed`` an int ≥ 0,
    ``relative_share`` a number in [0, 1], ``rgb``, ``depth`` and
    ``randomise`` booleans.

    ## Registered ids
    ``UCEVT-FlexibleRoom-v0`` (train); ``UCEVT-Suburb-v0``, ``UCEVT-Supermarket-v0``,
    ``UCEVT-ParkingLot-v0``, ``UCEVT-OldFactory-v0``, ``UCEVT-ContainerYard-v0``,
    ``UCEVT-DesertRuins-v0``, ``UCEVT-BrassGardens-v0``, ``UCEVT-ModularOldTown-v0``,
    ``UCEVT-RoofCity-v0`` (unseen). The table is ``uc_evt_bench.registry.SCENES``,
    one row per file in ``envs_assets/scenes``. In scenes with stairs and ramps
    tracker and people follow the ground; rho stays the horizontal distance.

    ## Version history
    - v0: initial release. Before the first tagged release the unseen scenes
      changed (2026-12-14: the waiting target, people's clearance, cars that
      ignore someone beside their rear half, and a tracker that drives out of
      a car that came onto it; 2026-12-14, later: the target that paces a
      follower more than 2.5 m behind, and people who give way); each time
      every leaderboard entry's unseen episodes were re-run. Session 38 fixed,
      within v0, arguments no protocol uses: ``max_steps`` above 500 (cut at
      500 by gymnasium's ``TimeLimit``), ``n_switches`` above about a third of
      ``max_steps`` (two switches could round onto one step, and every later
      one was skipped); every default and protocol episode is unchanged.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, scene: str | SceneSpec = "flexible_room", obs_size: int = 64, rgb: bool = False,
                 depth: bool = False, render_mode: str | None = None,
                 instructions: str | Path | Sequence[dict] | None = None,
                 n_switches: int = 4, relative_share: float = 0.0, distractors: int | None = None,
                 target_speed_mps: float | None = None, randomise: bool | None = None, layout_seed: int = 0,
                 theta_max_deg: float = rules.THETA_MAX_DEG, max_steps: int = 500, user: str | None = None):
        self._init_kwargs = {k: v for k, v in locals().items() if k not in ("self", "__class__")}
        spec = (scene if isinstance(scene, SceneSpec) else SceneSpec.load(scene_file(scene))).with_user(user)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if not (_is_int(obs_size) and 16 <= obs_size <= 1024):
            raise ValueError(f"obs_size must be an int in [16, 1024] pixels, got {obs_size!r}")
        obs_size = int(obs_size)  # a numpy int too, for the spaces' shapes
        if not (_is_int(max_steps) and max_steps >= 1):
            raise ValueError(f"max_steps must be an int >= 1 steps, got {max_steps!r}")
        if not (_is_int(n_switches) and 0 <= n_switches < max_steps):
            raise ValueError(f"n_switches must be an int in [0, max_steps = {max_steps}), got {n_switches!r}")
        if not (distractors is None or (_is_int(distractors) and 0 <= distractors <= MAX_DISTRACTORS)):
            raise ValueError(f"distractors must be None (the scene's count) or an int in [0, {MAX_DISTRACTORS}] "
                             f"(one appearance each), got {distractors!r}")
        if not (_is_real(theta_max_deg) and 0.0 < theta_max_deg <= 180.0):
            raise ValueError(f"theta_max_deg must be a number in (0, 180] degrees, got {theta_max_deg!r}")
        if not (_is_int(layout_seed) and layout_seed >= 0):
            raise ValueError(f"layout_seed must be an int >= 0, got {layout_seed!r}")
        for name, flag in (("rgb", rgb), ("depth", depth), ("randomise", randomise)):
            if not (isinstance(flag, (bool, np.bool_)) or (flag is None and name == "randomise")):
                raise ValueError(f"{name} must be True or False{' or None' if name == 'randomise' else ''}, "
                                 f"got {flag!r}")
        if not (_is_real(relative_share) and 0.0 <= relative_share <= 1.0):
            raise ValueError(f"relative_share must be in [0, 1], got {relative_share!r}")
        target_speed_mps = _speed_range(target_speed_mps)
        self.spec_scene, self.render_mode = spec, render_mode
        self.obs_size, self.n_switches, self.relative_share = obs_size, n_switches, float(relative_share)
        self.distractors = spec.distractors if distractors is None else int(distractors)
        if not 0 <= self.distractors <= MAX_DISTRACTORS:  # the argument is checked above; this is the scene's own
            raise ValueError(f"scene {spec.name!r} asks for {self.distractors} distractors; a scene may have 0 to "
                             f"{MAX_DISTRACTORS} (one appearance each)")
        self.target_speed_mps, self.layout_seed = target_speed_mps, layout_seed
        self.randomise = spec.randomise_by_default if randomise is None else bool(randomise)
        self.theta_max_deg, self.max_steps = float(theta_max_deg), int(max_steps)
        self.with_rgb, self.with_depth = rgb, depth

        self.instruction_space = InstructionSpace(load_instructions(instructions))
        obs = {"mask": spaces.Box(0, 255, (obs_size, obs_size, 3), np.uint8), "instruction": self.instruction_space}
        if rgb:
            obs["rgb"] = spaces.Box(0, 255, (obs_size, obs_size, 3), np.uint8)
        if depth:
            obs["depth"] = spaces.Box(0.0, FAR_M, (obs_size, obs_size, 1), np.float32)
        self.observation_space = spaces.Dict(obs)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.world = World(spec, obs_size, DT_S)
        self._frame = None

    # -- gymnasium API -------------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        layout_rng = rng if self.randomise else np.random.default_rng(self.layout_seed)
        low, high = self.target_speed_mps
        speed = low if low == high else float(rng.uniform(low, high))
        self.world.reset(rng, layout_rng, self.distractors, speed, DISTRACTOR_SPEED_MPS)
        self.schedule = make_schedule(rng, self.instruction_space.instructions, self.n_switches, self.relative_share,
                                      self.max_steps)
        self._next_switch, self._current = 1, self.schedule[0]
        self.steps, self.lost_steps = 0, 0
        obs, info = self._observe(True, None, *self._look())
        info["schedule"] = [(s.step, s.instruction.text, s.goal.rho_cm, s.goal.theta_deg) for s in self.schedule]
        info["target_speed_mps"] = speed
        info["target_attributes"] = self.world.target.variant.attributes  # words an instruction may name it by
        return obs, info

    def step(self, action):
        linear, angular = self._check_action(action)
        goal = self._current.goal
        waits, lead = self.spec_scene.target_waits_s, self.spec_scene.target_lead_m
        self.world.step(linear * LINEAR_SCALE_MPS, angular * ANGULAR_SCALE_DPS, self.np_random,
                        target_waits=waits is not None and self.lost_steps * DT_S >= waits,
                        target_paces=lead is not None and self.world.target_polar()[0] > 100.0 * lead)
        self.steps += 1
        switched = self._next_switch < len(self.schedule) and self.schedule[self._next_switch].step == self.steps
        if switched:
            self._current = self.schedule[self._next_switch]
            self._next_switch += 1
        rho, theta, visible = self._look()
        reward = rules.tracking_reward(rho, theta, goal.rho_cm, goal.theta_deg, rules.RHO_MAX_CM, self.theta_max_deg)
        self.lost_steps = 0 if visible else self.lost_steps + 1
        end_reason = ("lost" if rules.lost(self.lost_steps) else "collision" if rules.collided(rho, theta)
                      else "max_steps" if self.steps >= self.max_steps else None)
        obs, info = self._observe(switched, end_reason, rho, theta, visible)
        return obs, reward, end_reason in ("lost", "collision"), end_reason == "max_steps", info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from uc_evt_bench.envs.picture import env_picture  # drawing is only needed for people watching

        return env_picture(self)

    def close(self):
        self.world.close()

    # -- helpers ---------------------------------------------------------------------------------------------------
    def _look(self) -> tuple[float, float, bool]:
        """Render the camera; (rho_cm, theta_deg, target visible) of the world as it is now."""
        rho, theta = self.world.target_polar()
        self._frame = self.world.render()
        return rho, theta, rules.target_visible(self._frame.target_pixels, rho, theta)

    def _observe(self, switched: bool, end_reason, rho: float, theta: float, visible: bool):
        frame = self._frame
        obs = {"mask": frame.mask, "instruction": self._current.instruction.text}
        if self.with_rgb:
            obs["rgb"] = np.ascontiguousarray(frame.rgb)
        if self.with_depth:
            obs["depth"] = frame.depth[:, :, None].copy()
        goal = self._current.goal
        info = {"rho": rho, "theta": theta, "goal_rho": goal.rho_cm, "goal_theta": goal.theta_deg,
                "target_bbox": frame.target_bbox, "target_visible": visible, "lost_steps": self.lost_steps,
                "instruction_switched": switched, "end_reason": end_reason, "step": self.steps}
        return obs, info

    @staticmethod
    def _check_action(action) -> tuple[float, float]:
        # the common case, without conversions
        if isinstance(action, np.ndarray) and action.shape == (2,) and action.dtype.kind == "f":
            a = action
        else:
            try:
                a = np.asarray(action, dtype=np.float64)
            except (TypeError, ValueError):
                a = None
        if a is None or a.shape != (2,) or not (math.isfinite(a[0]) and math.isfinite(a[1])):
            raise ValueError("action must be 2 finite numbers in [-1, 1]: [linear × 100 cm/s forward, "
                             f"angular × 30 deg/s right]; got {action!r}")
        return float(min(max(a[0], -1.0), 1.0)), float(min(max(a[1], -1.0), 1.0))

    def __getstate__(self):
        return self._init_kwargs

    def __setstate__(self, state):
        self.__init__(**state)
