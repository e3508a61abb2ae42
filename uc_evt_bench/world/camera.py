"""The tracker's first-person camera: one TinyRenderer call gives RGB, depth and the segmentation mask."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pybullet as p

from uc_evt_bench.geometry import CAMERA_HFOV_DEG
from uc_evt_bench.world import categories

NEAR_M, FAR_M = 0.05, 40.0


class Camera:
    """A level pinhole camera of ``CAMERA_HFOV_DEG`` on a square image of ``size`` pixels."""

    def __init__(self, client: int, size: int):
        self.client, self.size = client, size
        # Square image: the vertical field of view equals the horizontal one.
        self.projection = p.computeProjectionMatrixFOV(CAMERA_HFOV_DEG, 1.0, NEAR_M, FAR_M)

    def render(self, eye, yaw: float, light: dict, size: int | None = None):
        """(rgb (S, S, 3) uint8 view, z-buffer (S, S) float32, seg (S, S) int32 body ids) looking along ``yaw``."""
        s = size or self.size
        target = (eye[0] + math.cos(yaw), eye[1] + math.sin(yaw), eye[2])
        view = p.computeViewMatrix(eye, target, (0.0, 0.0, 1.0), physicsClientId=self.client)
        _, _, rgba, zbuf, seg = p.getCameraImage(s, s, view, self.projection, renderer=p.ER_TINY_RENDERER,
                                                 physicsClientId=self.client, **light)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(s, s, 4)[:, :, :3]
        return rgb, np.asarray(zbuf, dtype=np.float32).reshape(s, s), np.asarray(seg, dtype=np.int32).reshape(s, s)


def zbuffer_to_depth(zbuf: np.ndarray) -> np.ndarray:
    """Metres along the optical axis from OpenGL's non-linear depth buffer."""
    return FAR_M * NEAR_M / (FAR_M - (FAR_M - NEAR_M) * zbuf)


class MaskPainter:
    """Turns a segmentation buffer of body ids into the category-coloured mask and the target's box."""

    def __init__(self, body_category: dict[int, int], target_body: int):
        # lut[id + 1] is the category of body ``id``; index 0 is "no body" (-1 in the buffer).
        lut = np.zeros(max(body_category, default=0) + 2, dtype=np.uint8)
        for body, cat in body_category.items():
            lut[body + 1] = cat
        self.lut, self.target_body = lut, target_body
        self.body_rgb = categories.PALETTE[lut]  # colour of each body id, so one gather paints the mask

    def paint(self, seg: np.ndarray) -> np.ndarray:
        return np.take(self.body_rgb, seg + 1, axis=0)

    def target(self, seg: np.ndarray):
        """(normalised box (cx, cy, w, h) or None, pixel count) of the target in ``seg``."""
        return box_of(seg == self.target_body)


def target_box(mask: np.ndarray):
    """Normalised (cx, cy, w, h) of a mask observation's white (target) pixels, or None when none are seen."""
    return box_of(np.all(mask == 255, axis=-1))[0]


def box_of(pixels: np.ndarray):
    """(normalised box (cx, cy, w, h) of the True pixels or None, their count) of a boolean image."""
    on = pixels.view(np.uint8)
    count = cv2.countNonZero(on)
    if count == 0:
        return None, 0
    x, y, w, h = cv2.boundingRect(on)
    rows, cols = pixels.shape
    return ((x + w / 2) / cols, (y + h / 2) / rows, w / cols, h / rows), count
