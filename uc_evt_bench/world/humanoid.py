"""Articulated humanoids: 18 appearance variants and a walking gait whose limb swing follows speed.

A humanoid is a PyBullet multibody with the torso as base and nine revolute
links (head, upper/lower arms, upper/lower legs), all swinging about the
body's lateral (y) axis; the body faces its local +x.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pybullet as p

from uc_evt_bench.assets import ASSETS

# Body proportions as fractions of the standing height H.
_HIP_Z, _SHOULDER_Z, _TORSO_Z = 0.50, 0.81, 0.66
_LEG_SEG, _ARM_SEG = 0.25, 0.17
HEAD, UARM_L, LARM_L, UARM_R, LARM_R, ULEG_L, LLEG_L, ULEG_R, LLEG_R = range(9)
JOINTS = list(range(9))


@dataclass(frozen=True)
class HumanoidVariant:
    """One appearance: clothing colours, body size and the words an instruction may use for it."""

    name: str
    shirt_rgb: tuple[float, float, float]
    trousers_rgb: tuple[float, float, float]
    skin_rgb: tuple[float, float, float]
    height_m: float
    width_scale: float  # shoulder and hip width relative to a medium build
    attributes: tuple[str, ...]


@cache
def load_variants(path: str | None = None) -> tuple[HumanoidVariant, ...]:
    """The appearance variants described in ``envs_assets/humanoids.json`` (or ``path``)."""
    data = json.loads(Path(path or ASSETS / "humanoids.json").read_text())
    return tuple(HumanoidVariant(name=r["name"], shirt_rgb=tuple(r["shirt_rgb"]), trousers_rgb=tuple(r["trousers_rgb"]),
                                 skin_rgb=tuple(r["skin_rgb"]), height_m=float(r["height_m"]),
                                 width_scale=float(r["width_scale"]), attributes=tuple(r["attributes"]))
                 for r in data["humanoids"])


def humanoid_shapes(client: int, variant: HumanoidVariant) -> tuple:
    """The visual shapes of ``variant`` (create once per client, spawn many times)."""
    H, ws = variant.height_m, variant.width_scale
    shirt, trousers, skin = (list(c) + [1.0] for c in (variant.shirt_rgb, variant.trousers_rgb, variant.skin_rgb))

    def box(half, rgba, offset=(0.0, 0.0, 0.0)):
        return p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, visualFramePosition=offset,
                                   physicsClientId=client)

    torso = box([0.055 * H * ws, 0.10 * H * ws, (_SHOULDER_Z - _HIP_Z) / 2 * H], shirt)
    arm_half = [0.022 * H, 0.022 * H, _ARM_SEG / 2 * H]
    leg_half = [0.033 * H * ws, 0.033 * H * ws, _LEG_SEG / 2 * H]
    arm_y = (0.10 * ws + 0.024) * H
    leg_y = 0.05 * H * ws
    down_arm, down_leg = (0, 0, -_ARM_SEG / 2 * H), (0, 0, -_LEG_SEG / 2 * H)
    links = [  # (visual, parent link index (0 = torso), joint position in the parent's frame)
        (box([0.05 * H, 0.045 * H, 0.085 * H], skin, (0, 0, 0.085 * H)), 0,
         (0, 0, (_SHOULDER_Z - _TORSO_Z + 0.02) * H)),
        (box(arm_half, shirt, down_arm), 0, (0, arm_y, (_SHOULDER_Z - _TORSO_Z) * H)),
        (box(arm_half, skin, down_arm), UARM_L + 1, (0, 0, -_ARM_SEG * H)),
        (box(arm_half, shirt, down_arm), 0, (0, -arm_y, (_SHOULDER_Z - _TORSO_Z) * H)),
        (box(arm_half, skin, down_arm), UARM_R + 1, (0, 0, -_ARM_SEG * H)),
        (box(leg_half, trousers, down_leg), 0, (0, leg_y, (_HIP_Z - _TORSO_Z) * H)),
        (box(leg_half, trousers, down_leg), ULEG_L + 1, (0, 0, -_LEG_SEG * H)),
        (box(leg_half, trousers, down_leg), 0, (0, -leg_y, (_HIP_Z - _TORSO_Z) * H)),
        (box(leg_half, trousers, down_leg), ULEG_R + 1, (0, 0, -_LEG_SEG * H)),
    ]
    return torso, tuple(links)


def spawn_humanoid(client: int, shapes: tuple) -> int:
    """Create a humanoid body from ``humanoid_shapes``; returns its body id."""
    torso, links = shapes
    n = len(links)
    return p.createMultiBody(
        baseMass=0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=torso, basePosition=[0, 0, -50],
        linkMasses=[0] * n, linkCollisionShapeIndices=[-1] * n, linkVisualShapeIndices=[v for v, _, _ in links],
        linkPositions=[pos for _, _, pos in links], linkOrientations=[[0, 0, 0, 1]] * n,
        linkInertialFramePositions=[[0, 0, 0]] * n, linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
        linkParentIndices=[parent for _, parent, _ in links], linkJointTypes=[p.JOINT_REVOLUTE] * n,
        linkJointAxis=[[0, 1, 0]] * n, physicsClientId=client)


def gait_angles(phase: float, speed_mps: float) -> list[list[float]]:
    """Joint angles [rad] of the walking cycle at ``phase``; swing grows with speed, zero when standing."""
    swing = min(0.55, 0.45 * speed_mps)  # hip swing amplitude; saturates when running
    s = math.sin(phase)
    hip_l, hip_r = -swing * s, swing * s  # negative swings the leg forward
    knee_l = 1.4 * swing * max(0.0, math.sin(phase + math.pi / 2))
    knee_r = 1.4 * swing * max(0.0, math.sin(phase - math.pi / 2))
    arm = 0.8 * swing
    bend = -0.25 - 0.5 * swing  # elbows bend more when moving faster
    return [[0.0], [arm * s], [bend], [-arm * s], [bend], [hip_l], [knee_l], [hip_r], [knee_r]]


def stride_length_m(variant: HumanoidVariant) -> float:
    """Distance covered by one full gait cycle (two steps)."""
    return 0.8 * variant.height_m


def pose_humanoid(client: int, body: int, variant: HumanoidVariant, x: float, y: float, ground_z: float, yaw: float,
                  phase: float, speed_mps: float) -> None:
    """Place the humanoid with feet on ``ground_z`` facing ``yaw`` [rad], limbs at the gait ``phase``."""
    bob = 0.012 * variant.height_m * min(1.0, speed_mps) * abs(math.cos(phase))
    p.resetBasePositionAndOrientation(body, [x, y, ground_z + _TORSO_Z * variant.height_m + bob],
                                      [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)], physicsClientId=client)
    p.resetJointStatesMultiDof(body, JOINTS, gait_angles(phase, speed_mps), physicsClientId=client)
