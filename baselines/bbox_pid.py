"""The paper's bounding-box PID baseline (appendix D): a goal box chosen from the instruction's words, two PIDs.

- The goal: keyword rules map the instruction to (rho*, theta*) (absolute
  words set it, relative words move the goal in force), and the goal box is
  ``clip_bbox(polar_to_bbox(rho*, theta*))``, where a reference person there appears.
- The target box: the bounding box of the white pixels of the mask (the
  agent never reads ``info``).
- Linear velocity [cm/s] = PID on (goal box area - target box area) [px²];
  angular velocity [deg/s, right positive] = PID on (target centre x - goal
  centre x) [px], both in the observation's own pixels, clipped to ±100 cm/s and ±30 deg/s.
- While the target is out of sight the tracker stops and turns towards
  where it was last seen (the paper does not say; holding a forward speed
  blind only drives away).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from uc_evt_bench.envs.tracking_env import ANGULAR_SCALE_DPS, LINEAR_SCALE_MPS
from uc_evt_bench.geometry import clip_bbox, polar_to_bbox
from uc_evt_bench.oracle import PID, PIDGains
from uc_evt_bench.task.goals import CLOSE, FAR, LEFT, RIGHT, Goal, shifted
from uc_evt_bench.world.camera import target_box

MAX_LINEAR_CMPS = LINEAR_SCALE_MPS * 100.0
MAX_ANGULAR_DPS = ANGULAR_SCALE_DPS
PAPER_SPEED_GAINS = PIDGains(0.2, 0.01, 0.03)  # Table "fine-tuned parameter for Bbox-based PID"
PAPER_ANGLE_GAINS = PIDGains(0.05, 0.01, 0.1)
# The paper's gains are for its own image size and barely turn on this 64-px camera (1 px = 1.4 deg gives
# 0.07 deg/s per deg of error). Tuned by ``python -m baselines.tune_bbox_pid`` on seeds 0-7 (docs/runner.md).
TUNED_SPEED_GAINS = PIDGains(6.0, 0.6, 0.12)
TUNED_ANGLE_GAINS = PIDGains(1.0, 0.05, 0.05)

# The keyword rules. Goals are the paper's four (appendix B); steps are Table 4's relative changes.
NEUTRAL = Goal(350.0, 0.0)
STEP_RHO_CM, STEP_THETA_DEG = 150.0, 20.0
FARTHER_WORDS, CLOSER_WORDS = {"further", "greater", "increase"}, {"closer", "reduce"}
SIDE_MOTION_WORDS = {"shift", "move", "along"}  # "move left" shifts the goal; "keep ... on the left" sets it


@dataclass(frozen=True)
class BBoxPIDConfig:
    """The two controllers' gains and how the tracker searches when the target is out of sight."""

    speed: PIDGains = TUNED_SPEED_GAINS  # on the box-area error [px²] -> linear velocity [cm/s]
    angle: PIDGains = TUNED_ANGLE_GAINS  # on the box-centre x error [px] -> angular velocity [deg/s]
    search_turn: float = 1.0  # action[1] magnitude while the target is unseen (1 = 30 deg/s)


PAPER = BBoxPIDConfig(PAPER_SPEED_GAINS, PAPER_ANGLE_GAINS)


def goal_from_words(text: str, current: Goal | None) -> Goal:
    """The goal an instruction's words imply, given the goal in force (None at the episode's start)."""
    words = set(re.findall(r"[a-z]+", text.lower()))
    base = current or NEUTRAL
    side = -1.0 if "left" in words else 1.0 if "right" in words else 0.0
    if words & CLOSER_WORDS:
        return shifted(base, -STEP_RHO_CM, 0.0)
    if words & FARTHER_WORDS or {"far", "from", "you"} <= words:
        return shifted(base, STEP_RHO_CM, 0.0)
    if side and words & SIDE_MOTION_WORDS:
        return shifted(base, 0.0, side * STEP_THETA_DEG)
    if side:
        return LEFT if side < 0 else RIGHT
    if "far" in words:
        return FAR
    if words & {"close", "near"}:
        return CLOSE
    return base  # words the rules do not know leave the goal as it was


def target_box_px(mask: np.ndarray) -> tuple[float, float] | None:
    """(centre x [px], area [px²]) of the white (target) pixels' bounding box, or None if there are none."""
    box = target_box(mask)
    if box is None:
        return None
    rows, cols = mask.shape[:2]
    cx, _cy, w, h = box
    return (cx * cols, (w * cols) * (h * rows))


class InstructionGoal:
    """The goal in force over one episode: :func:`goal_from_words` applied once each time the instruction
    changes (a relative instruction moves the goal once, when it appears, not on every step it is shown)."""

    def __init__(self):
        self.goal: Goal | None = None
        self.text: str | None = None

    def __call__(self, text: str) -> Goal:
        if text != self.text:
            self.goal, self.text = goal_from_words(text, self.goal), text
        return self.goal


def goal_box_px(goal: Goal, size_px: int) -> tuple[float, float]:
    """(centre x [px], area [px²]) of the goal box on a ``size_px`` square image."""
    cx, _cy, w, h = clip_bbox(polar_to_bbox(goal.rho_cm, goal.theta_deg))
    return (cx * size_px, w * h * size_px * size_px)


class BBoxPID:
    """Bounding-box PID tracker: matches the target's mask box to the instruction's goal box."""

    def __init__(self, config: BBoxPIDConfig = BBoxPIDConfig()):
        self.config = config
        self.speed = PID(config.speed, MAX_LINEAR_CMPS)
        self.angle = PID(config.angle, MAX_ANGULAR_DPS)
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self.speed.reset()
        self.angle.reset()
        self.goal_in_force = InstructionGoal()
        self.last_side, self.seen = 1.0, False

    def act(self, observation) -> np.ndarray:
        goal = self.goal_in_force(observation["instruction"])
        mask = observation["mask"]
        box = target_box_px(mask)
        if box is None:
            self.seen = False
            return np.array([0.0, self.config.search_turn * self.last_side], dtype=np.float32)
        if not self.seen:  # back in sight: the error before the gap says nothing about its rate now
            self.speed.previous = self.angle.previous = None
            self.seen = True
        x, area = box
        goal_x, goal_area = goal_box_px(goal, mask.shape[1])
        self.last_side = 1.0 if x >= mask.shape[1] / 2.0 else -1.0
        linear = self.speed(goal_area - area)  # box too small -> drive forward
        right = self.angle(x - goal_x)  # target right of the goal box -> turn right
        return np.clip(np.array([linear / MAX_LINEAR_CMPS, right / MAX_ANGULAR_DPS], dtype=np.float32), -1.0, 1.0)


class PaperBBoxPID(BBoxPID):
    """The same tracker with the paper's gains unchanged."""

    def __init__(self):
        super().__init__(PAPER)
