"""The paper's per-step reward and the episode-end tests, as pure functions of plain values."""

from __future__ import annotations

RHO_MAX_CM = 750.0  # the tracker's visible range (the paper's rho_max)
THETA_MAX_DEG = 90.0  # the paper's theta_max; the authors' code divides by 45 instead (see README)
VIEW_HALF_ANGLE_DEG = 45.0  # half of the 90 deg field of view
COLLISION_RHO_CM = 100.0  # closer than this with the target in front ends the episode
MAX_LOST_STEPS = 50  # terminated once the target has been out of sight for more than this many steps


def tracking_reward(rho_cm: float, theta_deg: float, goal_rho_cm: float, goal_theta_deg: float,
                    rho_max_cm: float = RHO_MAX_CM, theta_max_deg: float = THETA_MAX_DEG) -> float:
    """r = 1 - |rho - rho*| / rho_max - |theta - theta*| / theta_max (not clipped)."""
    return 1.0 - abs(rho_cm - goal_rho_cm) / rho_max_cm - abs(theta_deg - goal_theta_deg) / theta_max_deg


def target_visible(target_pixels: int, rho_cm: float, theta_deg: float) -> bool:
    """The authors' EarlyDoneWrapper rule: target pixels in the mask, inside the 90 deg, 750 cm view sector."""
    return target_pixels > 0 and abs(theta_deg) <= VIEW_HALF_ANGLE_DEG and rho_cm <= RHO_MAX_CM


def collided(rho_cm: float, theta_deg: float) -> bool:
    """The tracker ran into the target: closer than 100 cm with the target in front."""
    return rho_cm < COLLISION_RHO_CM and abs(theta_deg) <= VIEW_HALF_ANGLE_DEG


def lost(lost_steps: int) -> bool:
    """The target has been out of sight for more than ``MAX_LOST_STEPS`` consecutive steps."""
    return lost_steps > MAX_LOST_STEPS
