"""The tracker's first-person camera: one TinyRenderer call gives RGB, depth and the segmentation mask."""

from __future__ import annotations

import math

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
        """(rgb (S, S, 3) uint8, depth (S, S) float32 metres, seg (S, S) int32 body ids) looking along ``yaw``."""
        s = size or self.size
        target = (eye[0] + math.cos(yaw), eye[1] + math.sin(yaw), eye[2])
        view = p.computeViewMatrix(eye, target, (0.0, 0.0, 1.0), physicsClientId=self.client)
        _, _, rgba, zbuf, seg = p.getCameraImage(s, s, view, self.projection, renderer=p.ER_TINY_RENDERER,
                                                 physicsClientId=self.client, **light)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(s, s, 4)[:, :, :3]
        zbuf = np.asarray(zbuf, dtype=np.float32).reshape(s, s)
        depth = FAR_M * NEAR_M / (FAR_M - (FAR_M - NEAR_M) * zbuf)
        return rgb, depth, np.asarray(seg, dtype=np.int32).reshape(s, s)


class MaskPainter:
    """Turns a segmentation buffer of body ids into the category-coloured mask."""

    def __init__(self, body_category: dict[int, int]):
        # lut[id + 1] is the category of body ``id``; index 0 is "no body" (-1 in the buffer).
        lut = np.zeros(max(body_category, default=0) + 2, dtype=np.uint8)
        for body, cat in body_category.items():
            lut[body + 1] = cat
        self.lut = lut

    def categories(self, seg: np.ndarray) -> np.ndarray:
        return self.lut[seg + 1]

    @staticmethod
    def paint(cats: np.ndarray) -> np.ndarray:
        return categories.PALETTE[cats]


def mask_bbox(is_target: np.ndarray):
    """Normalised (cx, cy, w, h) of the True pixels, or None when there are none."""
    rows = np.flatnonzero(is_target.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(is_target.any(axis=0))
    h, w = is_target.shape
    y0, y1, x0, x1 = int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
    return ((x0 + x1) / (2 * w), (y0 + y1) / (2 * h), (x1 - x0) / w, (y1 - y0) / h)
