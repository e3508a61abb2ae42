"""One teacher episode, recorded as a Minari ``EpisodeBuffer`` (observations and infos: T + 1 rows; the rest: T)."""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from minari.data_collector import EpisodeBuffer

from uc_evt_bench.data.records import INFO_KEYS, NO_BOX, goal_box, iou_reward
from uc_evt_bench.data.teacher import EXPERTS, NoisyPIDTeacher, goal_at, make_expert, sample_goal_schedule
from uc_evt_bench.task.goals import RHO_RANGE_CM, THETA_RANGE_DEG, Goal

TEACHER_STREAM = 0x7EAC  # the teacher's random stream is (TEACHER_STREAM, episode seed): the seed alone replays it


@dataclass(frozen=True)
class TeacherConfig:
    """How the teacher behaves (appendix C) and how often the goal changes."""

    random_prob: float = 0.15  # chance per step to start a burst of one random action
    max_hold: int = 4  # a burst holds its action for L ∈ [1, max_hold] steps
    n_switches: int = 4  # goal switches per episode after the first goal (the paper's 0-4; we take the most)
    fixed_goal: tuple[float, float] | None = None  # (rho* cm, theta* deg) for every step instead of drawn goals
    expert: str = "state-pid"  # the noise-free policy: the paper's PID or another of data.teacher.EXPERTS

    def __post_init__(self):
        if self.expert not in EXPERTS:
            raise ValueError(f"expert must be one of {EXPERTS}, got {self.expert!r}")
        if not (0.0 <= self.random_prob <= 1.0 and isinstance(self.max_hold, int) and self.max_hold >= 1):
            raise ValueError(f"random_prob must be in [0, 1] and max_hold an int >= 1 steps, got {self.random_prob!r}, "
                             f"{self.max_hold!r}")
        if not (isinstance(self.n_switches, int) and self.n_switches >= 0):
            raise ValueError(f"n_switches must be an int >= 0, got {self.n_switches!r}")
        if self.fixed_goal is not None:
            rho, theta = self.fixed_goal
            if not (RHO_RANGE_CM[0] <= rho <= RHO_RANGE_CM[1] and THETA_RANGE_DEG[0] <= theta <= THETA_RANGE_DEG[1]):
                raise ValueError(f"fixed_goal must be (rho* cm, theta* deg) within [{RHO_RANGE_CM[0]:g}, "
                                 f"{RHO_RANGE_CM[1]:g}] cm and [{THETA_RANGE_DEG[0]:g}, {THETA_RANGE_DEG[1]:g}] deg, "
                                 f"the instructions' goals, got {self.fixed_goal!r}")


def collect_episode(env: gym.Env, seed: int, config: TeacherConfig = TeacherConfig(),
                    episode_id: int | None = None) -> EpisodeBuffer:
    """Run the noisy teacher for one episode of ``env`` reset with ``seed``; the record replays from the seed."""
    rng = np.random.default_rng((TEACHER_STREAM, seed))
    fixed = None if config.fixed_goal is None else Goal(*map(float, config.fixed_goal))
    schedule = sample_goal_schedule(rng, config.n_switches, env.unwrapped.max_steps, fixed)
    switch_steps = {s.step for s in schedule[1:]}
    obs, info = env.reset(seed=seed)
    teacher = NoisyPIDTeacher(rng, config.random_prob, config.max_hold, make_expert(config.expert, env))
    masks, boxes, actions, rewards, terms, truncs = [obs["mask"]], [], [], [], [], []
    infos = {k: [] for k in INFO_KEYS}
    t = 0
    while True:
        goal = goal_at(schedule, t)
        box = goal_box(goal.rho_cm, goal.theta_deg)
        boxes.append(box)
        _record_info(infos, info, goal, box)
        if t in switch_steps:
            teacher.new_goal()
        action, noisy = teacher.act(info["rho"], info["theta"], goal, info)
        infos["random_action"].append(noisy)
        obs, _env_reward, terminated, truncated, info = env.step(action)
        actions.append(action)
        rewards.append(iou_reward(box, info["target_bbox"]))  # the goal the action was chosen for
        terms.append(bool(terminated))
        truncs.append(bool(truncated))
        masks.append(obs["mask"])
        t += 1
        if terminated or truncated:
            break
    goal = goal_at(schedule, t)
    box = goal_box(goal.rho_cm, goal.theta_deg)
    boxes.append(box)
    _record_info(infos, info, goal, box)
    infos["random_action"].append(False)

    observations = {"mask": np.stack(masks), "goal_box": np.asarray(boxes, dtype=np.float32)}
    return EpisodeBuffer(
        id=episode_id, seed=int(seed), observations=observations, actions=np.stack(actions).astype(np.float32),
        rewards=rewards, terminations=terms, truncations=truncs,
        infos=_info_columns(infos))


def _info_columns(infos: dict) -> dict:
    # Minari 0.5.4's arrow decoder cannot read back a 1-D ndarray info (its shape tag is empty): scalars go in as
    # lists, only the (T + 1, 4) box column as an array.
    out = {k: [bool(x) for x in v] if k in ("target_visible", "random_action") else [float(x) for x in v]
           for k, v in infos.items() if k != "target_bbox"}
    out["target_bbox"] = np.asarray(infos["target_bbox"], dtype=np.float32)
    return out


def _record_info(infos: dict, info: dict, goal, box) -> None:
    bbox = info["target_bbox"]
    infos["rho"].append(info["rho"])
    infos["theta"].append(info["theta"])
    infos["goal_rho"].append(goal.rho_cm)
    infos["goal_theta"].append(goal.theta_deg)
    infos["iou"].append(iou_reward(box, bbox))
    infos["target_bbox"].append(NO_BOX if bbox is None else bbox)
    infos["target_visible"].append(bool(info["target_visible"]))
