"""The picture for people (``render_mode="rgb_array"``): first-person RGB, mask with boxes, top-down map."""

from __future__ import annotations

import math

import cv2
import numpy as np

from uc_evt_bench.geometry import clip_bbox, polar_to_bbox
from uc_evt_bench.world.categories import PALETTE

PANEL = 256  # pixels per panel side
GOAL_BGR, TARGET_BGR = (0, 0, 255), (0, 220, 255)  # red goal box, yellow target box (OpenCV is BGR)


def env_picture(env) -> np.ndarray:
    """(PANEL + caption, 3·PANEL, 3) uint8 RGB picture of the env's current state."""
    world = env.world
    frame = world.render(PANEL)
    rgb = cv2.cvtColor(np.ascontiguousarray(frame.rgb), cv2.COLOR_RGB2BGR)
    mask = cv2.cvtColor(frame.mask, cv2.COLOR_RGB2BGR)
    goal = env._current.goal
    _draw_box(mask, clip_bbox(polar_to_bbox(goal.rho_cm, goal.theta_deg)), GOAL_BGR)
    if frame.target_bbox:
        _draw_box(mask, frame.target_bbox, TARGET_BGR)
    top = top_down(world, goal.rho_cm, goal.theta_deg)
    caption = np.full((40, 3 * PANEL, 3), 30, np.uint8)
    rho, theta = world.target_polar()
    text = f"{env._current.instruction.text}   rho {rho:.0f} cm, theta {theta:+.0f} deg, step {env.steps}"
    cv2.putText(caption, text[:110], (8, 26), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (235, 235, 235), 1, cv2.LINE_AA)
    picture = np.vstack([np.hstack([rgb, mask, top]), caption])
    return cv2.cvtColor(picture, cv2.COLOR_BGR2RGB)


def top_down(world, goal_rho_cm: float, goal_theta_deg: float) -> np.ndarray:
    """A PANEL×PANEL BGR map: ground height, obstacles, cars, people, the tracker with its view sector,
    the goal spot."""
    grid = world.scene.grid
    nx, ny = grid.shape
    heights = grid.height_m
    span = float(np.ptp(heights)) or 1.0
    shade = (60 + 80 * (heights - heights.min()) / span).astype(np.uint8)
    img = np.dstack([shade] * 3)
    img[grid.blocked] = PALETTE[3][::-1]
    # Grid rows are x, columns y; show x to the right and y up.
    img = np.ascontiguousarray(np.flipud(img.transpose(1, 0, 2)))
    img = cv2.resize(img, (PANEL, PANEL), interpolation=cv2.INTER_NEAREST)
    sx, sy = PANEL / (nx * grid.resolution_m), PANEL / (ny * grid.resolution_m)

    def px(x, y):
        return (int((x - grid.origin_m[0]) * sx), int(PANEL - (y - grid.origin_m[1]) * sy))

    t = world.tracker
    reach = 7.5 * sx  # the 750 cm view range
    cv2.ellipse(img, px(t.x, t.y), (int(reach), int(reach)), -math.degrees(t.yaw), -45, 45, (90, 160, 90), 1)
    for edge in (-math.pi / 4, math.pi / 4):
        cv2.line(img, px(t.x, t.y), px(t.x + 7.5 * math.cos(t.yaw + edge), t.y + 7.5 * math.sin(t.yaw + edge)),
                 (90, 160, 90), 1)
    gx = t.x + goal_rho_cm / 100 * math.cos(t.yaw - math.radians(goal_theta_deg))
    gy = t.y + goal_rho_cm / 100 * math.sin(t.yaw - math.radians(goal_theta_deg))
    cv2.drawMarker(img, px(gx, gy), GOAL_BGR, cv2.MARKER_CROSS, 10, 2)
    traffic = world.scene.traffic
    for car in traffic.cars if traffic else ():
        c, s = math.cos(car.yaw), math.sin(car.yaw)
        hx, hy = car.half
        corners = [px(car.x + c * dx - s * dy, car.y + s * dx + c * dy)
                   for dx, dy in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))]
        cv2.fillConvexPoly(img, np.array(corners, np.int32), tuple(int(v) for v in PALETTE[5][::-1]))
    for k, person in enumerate(world.people):
        colour = (255, 255, 255) if k == 0 else tuple(int(c) for c in PALETTE[2][::-1])
        cv2.circle(img, px(person.walker.x, person.walker.y), max(2, int(0.25 * sx)), colour, -1)
    cv2.circle(img, px(t.x, t.y), max(3, int(0.3 * sx)), (255, 170, 40), -1)
    tip = px(t.x + 0.6 * math.cos(t.yaw), t.y + 0.6 * math.sin(t.yaw))
    cv2.line(img, px(t.x, t.y), tip, (255, 170, 40), 2)
    return img


def _draw_box(img: np.ndarray, box, colour) -> None:
    cx, cy, w, h = box
    x0, y0 = int((cx - w / 2) * PANEL), int((cy - h / 2) * PANEL)
    x1, y1 = int((cx + w / 2) * PANEL), int((cy + h / 2) * PANEL)
    cv2.rectangle(img, (x0, y0), (max(x0, x1 - 1), max(y0, y1 - 1)), colour, 2)
