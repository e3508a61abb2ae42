"""Camera geometry shared by the env, the agents and the goal aligner.

Conventions (stated once, here):
- rho is the *horizontal* distance from the tracker's camera to the target's
  vertical axis, in cm; theta is the bearing of the target relative to the
  tracker's heading, in degrees, negative when the target is left of centre.
- Boxes are normalised image boxes ``(cx, cy, w, h)`` in [0, 1]: ``cx`` grows
  to the right, ``cy`` grows downward (image rows), ``w``/``h`` are fractions
  of the image width/height.
- The camera is a pinhole at ``CAMERA_HEIGHT_M`` above the tracker's floor,
  looking level, with ``CAMERA_HFOV_DEG`` horizontal field of view on a
  square image (so the vertical field of view is the same).
"""

from __future__ import annotations

import math

CAMERA_HEIGHT_M = 1.0
CAMERA_HFOV_DEG = 90.0
# The reference person the geometry assumes: about the mean height of the 18
# humanoid variants (envs_assets/humanoids.json, 1.74 m); the width is the
# median mask-box width while following a walking person (mostly seen from
# behind, arms swinging), measured by scripts/calibrate_geometry.py.
PERSON_HEIGHT_M = 1.75
PERSON_WIDTH_M = 0.53

FOCAL = 0.5 / math.tan(math.radians(CAMERA_HFOV_DEG) / 2.0)  # normalised focal length

Box = tuple[float, float, float, float]


def polar_to_bbox(rho_cm: float, theta_deg: float) -> Box:
    """The normalised box (cx, cy, w, h) where a standing reference person at (rho, theta) appears.

    The box is not clipped to the image, so it stays invertible; callers that
    compare with a mask box clip it with :func:`clip_bbox`.
    """
    if not rho_cm > 0:
        raise ValueError(f"rho_cm must be > 0 (horizontal distance in cm), got {rho_cm!r}")
    theta = math.radians(theta_deg)
    if abs(theta) >= math.pi / 2:
        raise ValueError(f"theta_deg must be in (-90, 90) to be in front of the camera, got {theta_deg!r}")
    depth_m = rho_cm / 100.0 * math.cos(theta)  # distance along the optical axis
    cx = 0.5 + FOCAL * math.tan(theta)
    top = 0.5 - FOCAL * (PERSON_HEIGHT_M - CAMERA_HEIGHT_M) / depth_m
    bottom = 0.5 + FOCAL * CAMERA_HEIGHT_M / depth_m
    w = FOCAL * PERSON_WIDTH_M / depth_m
    return (cx, (top + bottom) / 2.0, w, bottom - top)


def bbox_to_polar(bbox: Box) -> tuple[float, float]:
    """Inverse of :func:`polar_to_bbox`: (rho_cm, theta_deg) of a person seen in ``bbox``.

    Depth comes from the box height, the cue that does not change with the
    person's pose or heading; theta from the box centre.
    """
    cx, _cy, _w, h = _check_box(bbox)
    if not h > 0:
        raise ValueError(f"bbox height must be > 0, got {h!r}")
    depth_m = FOCAL * PERSON_HEIGHT_M / h
    theta = math.atan((cx - 0.5) / FOCAL)
    return (depth_m / math.cos(theta) * 100.0, math.degrees(theta))


def bbox_top_to_polar(bbox: Box) -> tuple[float, float] | None:
    """(rho_cm, theta_deg) of a standing person whose head is at ``bbox``'s top edge, for a box cut short from
    below (feet hidden behind something low): its height would put the person too far. None where the top edge
    is not above the horizon, where no standing person's head can be."""
    cx, cy, _w, h = _check_box(bbox)
    top = cy - h / 2
    if not top < 0.5 - 1e-3:
        return None
    depth_m = FOCAL * (PERSON_HEIGHT_M - CAMERA_HEIGHT_M) / (0.5 - top)
    theta = math.atan((cx - 0.5) / FOCAL)
    return (depth_m / math.cos(theta) * 100.0, math.degrees(theta))


def clip_bbox(bbox: Box) -> Box:
    """The part of ``bbox`` inside the image, as (cx, cy, w, h)."""
    cx, cy, w, h = _check_box(bbox)
    x0, x1 = max(0.0, cx - w / 2), min(1.0, cx + w / 2)
    y0, y1 = max(0.0, cy - h / 2), min(1.0, cy + h / 2)
    return ((x0 + x1) / 2, (y0 + y1) / 2, max(0.0, x1 - x0), max(0.0, y1 - y0))


def bbox_iou(a: Box, b: Box) -> float:
    """Intersection over union of two (cx, cy, w, h) boxes; 0 when both are empty."""
    ax, ay, aw, ah = _check_box(a)
    bx, by, bw, bh = _check_box(b)
    ix = max(0.0, min(ax + aw / 2, bx + bw / 2) - max(ax - aw / 2, bx - bw / 2))
    iy = max(0.0, min(ay + ah / 2, by + bh / 2) - max(ay - ah / 2, by - bh / 2))
    inter = ix * iy
    union = aw * ah + bw * bh - inter
    return inter / union if union > 0 else 0.0


def _check_box(bbox) -> Box:
    try:
        cx, cy, w, h = (float(v) for v in bbox)
    except (TypeError, ValueError):
        raise ValueError(f"expected a box (cx, cy, w, h) of four numbers, got {bbox!r}") from None
    if not all(math.isfinite(v) for v in (cx, cy, w, h)) or w < 0 or h < 0:
        raise ValueError(f"expected a finite box (cx, cy, w, h) with w, h >= 0, got {bbox!r}")
    return (cx, cy, w, h)
