"""The paper's state-based PID tracker (appendix C): a privileged oracle that reads ground truth from ``info``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uc_evt_bench.envs.tracking_env import ANGULAR_SCALE_DPS, DT_S, LINEAR_SCALE_MPS
from uc_evt_bench.geometry import CAMERA_HFOV_DEG


@dataclass(frozen=True)
class PIDGains:
    kp: float
    ki: float
    kd: float


SPEED_GAINS = PIDGains(5.0, 0.1, 0.05)  # on the distance error [cm] -> linear velocity [cm/s]
ANGLE_GAINS = PIDGains(1.0, 0.01, 0.0)  # on the bearing error [deg] -> angular velocity [deg/s]


class PID:
    """A discrete PID at the env's control period, with the integral clamped so it cannot wind up."""

    def __init__(self, gains: PIDGains, output_limit: float, dt: float = DT_S):
        self.gains, self.limit, self.dt = gains, output_limit, dt
        self.reset()

    def reset(self) -> None:
        self.integral, self.previous = 0.0, None

    def __call__(self, error: float) -> float:
        g = self.gains
        if g.ki:
            bound = self.limit / g.ki
            self.integral = min(max(self.integral + error * self.dt, -bound), bound)
        derivative = 0.0 if self.previous is None else (error - self.previous) / self.dt
        self.previous = error
        return g.kp * error + g.ki * self.integral + g.kd * derivative


class StatePIDOracle:
    """Drives (rho, theta) to the instruction's goal from ground truth; privileged, so never ranked."""

    privileged = True

    def __init__(self, speed_gains: PIDGains = SPEED_GAINS, angle_gains: PIDGains = ANGLE_GAINS):
        self.speed = PID(speed_gains, LINEAR_SCALE_MPS * 100.0)
        self.angle = PID(angle_gains, ANGULAR_SCALE_DPS)

    def reset(self, seed: int | None = None) -> None:
        self.speed.reset()
        self.angle.reset()

    def act(self, observation, info) -> np.ndarray:
        linear_cmps = self.speed(info["rho"] - info["goal_rho"])  # too far -> forward
        right_dps = self.angle(info["theta"] - info["goal_theta"])  # target right of goal -> turn right
        return np.clip(np.array([linear_cmps / (LINEAR_SCALE_MPS * 100.0), right_dps / ANGULAR_SCALE_DPS],
                                dtype=np.float32), -1.0, 1.0)


class ExitBackingPID(StatePIDOracle):
    """The state PID that, while the target's bearing is outside the camera's view (|theta| > half the 90° field),
    backs away at full speed turning at full rate towards it: a target that crosses close by sweeps past the
    tracker's 30°/s, and backing away slows its sweep (``hievt-search``'s exit reflex, with the truth). Not in the
    paper; a data teacher (``collect --expert state-pid-exit``). The PID runs every step, so its state stays current."""

    def act(self, observation, info) -> np.ndarray:
        action = super().act(observation, info)
        if abs(info["theta"]) > CAMERA_HFOV_DEG / 2:
            return np.array([-1.0, np.sign(info["theta"])], dtype=np.float32)
        return action
