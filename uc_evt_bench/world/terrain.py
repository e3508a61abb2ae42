"""Terrain: raised platforms, stairs, ramps and floor patches — their boxes and the ground heights they give the grid.

Stairs and ramps give the grid a linear height along their rising axis, so a
person's feet follow a smooth slope while the picture shows steps. Between
cells whose heights differ by more than ``grid.max_step_m`` (a platform's
edge, a staircase's side) the grid gets a blocked band two cells wide on
either side: nobody walks at a cliff's foot or on its very edge, so a target
standing on a terrace is never within 1 m (horizontally) of a tracker below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p
from scipy import ndimage

from uc_evt_bench.world import categories
from uc_evt_bench.world.navigation import OccupancyGrid

MAX_SLOPE = 0.8  # steepest stairs or ramp: rise over run (a 0.2 m cell then climbs at most 0.16 m)
STEP_RISE_M = 0.3  # rise of one drawn step (the grid itself rises linearly); few steps: every box costs render time
_AXES = {"+x": (0, 1), "-x": (0, -1), "+y": (1, 1), "-y": (1, -1)}  # (axis index, sign) of the rising direction


@dataclass(frozen=True)
class TerrainPiece:
    """An axis-aligned piece of ground: a platform top, stairs or a ramp rising along ``axis``, or a coloured patch."""

    type: str  # "platform", "stairs", "ramp" or "patch" (a flat coloured floor area, no height change)
    x: float  # centre [m]
    y: float
    hx: float  # half extents [m]
    hy: float
    top_m: float = 0.0  # height of the platform's top, or of the high end of stairs and ramps [m]
    base_m: float = 0.0  # height of the piece's foot (the low end of stairs and ramps) [m]
    axis: str = "+x"  # direction in which stairs and ramps rise
    rgb: tuple[tuple[float, float, float], ...] = ()  # colours to draw from; empty: the scene's terrain colours
    category: str = ""  # mask category; empty: "wall" for platforms and stairs, "background" for ramps and patches

    @classmethod
    def from_dict(cls, raw: dict) -> "TerrainPiece":
        piece = cls(**{**raw, "rgb": tuple(tuple(c) for c in raw.get("rgb", ()))})
        if piece.type not in ("platform", "stairs", "ramp", "patch"):
            raise ValueError(f"unknown terrain type {piece.type!r}")
        if piece.type in ("stairs", "ramp"):
            run = 2 * (piece.hx if _AXES[piece.axis][0] == 0 else piece.hy)
            if (piece.top_m - piece.base_m) / run > MAX_SLOPE:
                raise ValueError(f"{piece.type} at ({piece.x}, {piece.y}) is steeper than {MAX_SLOPE}")
        return piece


def build_terrain(client: int, pieces, colours, grid: OccupancyGrid) -> tuple[dict[int, int], np.ndarray]:
    """Create the pieces' bodies and write their heights into ``grid``.

    Returns ({body: mask category}, mask of sloped cells).
    """
    xs = grid.origin_m[0] + (np.arange(grid.shape[0]) + 0.5) * grid.resolution_m
    ys = grid.origin_m[1] + (np.arange(grid.shape[1]) + 0.5) * grid.resolution_m
    sloped = np.zeros(grid.shape, bool)
    body_category = {}
    for piece, rgba in zip(pieces, colours):
        bodies = []
        ii = np.flatnonzero(np.abs(xs - piece.x) <= piece.hx)
        jj = np.flatnonzero(np.abs(ys - piece.y) <= piece.hy)
        cells = np.ix_(ii, jj)
        if piece.type == "patch":
            bodies.append(_box(client, (piece.x, piece.y, piece.base_m + 0.005), (piece.hx, piece.hy, 0.005), rgba))
        elif piece.type == "platform":
            h = (piece.top_m - piece.base_m) / 2
            bodies.append(_box(client, (piece.x, piece.y, piece.base_m + h), (piece.hx, piece.hy, h), rgba))
            grid.height_m[cells] = piece.top_m
        else:
            axis, sign = _AXES[piece.axis]
            centre, half = (piece.x, piece.hx) if axis == 0 else (piece.y, piece.hy)
            along = (xs[ii] if axis == 0 else ys[jj]) - centre  # cell centres along the rising axis
            frac = np.clip(0.5 + sign * along / (2 * half), 0.0, 1.0)
            rise = piece.base_m + frac * (piece.top_m - piece.base_m)
            grid.height_m[cells] = rise[:, None] if axis == 0 else rise[None, :]
            sloped[cells] = True
            draw = _stairs if piece.type == "stairs" else _ramp
            bodies += draw(client, piece, axis, sign, rgba)
        name = piece.category or ("wall" if piece.type in ("platform", "stairs") else "background")
        body_category.update({b: categories.BY_NAME[name] for b in bodies})
    return body_category, sloped


def cliff_band(grid: OccupancyGrid) -> np.ndarray:
    """Cells within two cells of a height jump larger than ``max_step_m``, on both the high and the low side."""
    h = grid.height_m
    higher = ndimage.maximum_filter(h, size=3, mode="nearest") - h > grid.max_step_m
    lower = h - ndimage.minimum_filter(h, size=3, mode="nearest") > grid.max_step_m
    return ndimage.binary_dilation(higher | lower, structure=np.ones((3, 3), bool))


def elevation_levels(heights: np.ndarray, free: np.ndarray, min_share: float = 0.02) -> int:
    """How many distinct ground heights (to 0.1 m) hold at least ``min_share`` of the walkable cells (slopes do not)."""
    values, counts = np.unique(np.round(heights[free], 1), return_counts=True)
    return int(np.count_nonzero(counts >= min_share * counts.sum())) if values.size else 0


def _stairs(client, piece: TerrainPiece, axis: int, sign: int, rgba) -> list[int]:
    n = max(1, math.ceil((piece.top_m - piece.base_m) / STEP_RISE_M))
    half = piece.hx if axis == 0 else piece.hy
    depth = 2 * half / n
    bodies = []
    for k in range(n):
        top = piece.base_m + (k + 1) * (piece.top_m - piece.base_m) / n
        offset = sign * (-half + (k + 0.5) * depth)  # k = 0 is the lowest step
        hz = (top - piece.base_m) / 2
        if axis == 0:
            pos, ext = (piece.x + offset, piece.y, piece.base_m + hz), (depth / 2, piece.hy, hz)
        else:
            pos, ext = (piece.x, piece.y + offset, piece.base_m + hz), (piece.hx, depth / 2, hz)
        bodies.append(_box(client, pos, ext, rgba))
    return bodies


def _ramp(client, piece: TerrainPiece, axis: int, sign: int, rgba) -> list[int]:
    run = 2 * (piece.hx if axis == 0 else piece.hy)
    rise = piece.top_m - piece.base_m
    pitch = math.atan2(rise, run)
    thick = 0.1
    length = math.hypot(run, rise)
    # The slab's top face runs from (low end, base) to (high end, top); its centre sits half a thickness below.
    cz = piece.base_m + rise / 2 - thick / 2 * math.cos(pitch)
    shift = sign * thick / 2 * math.sin(pitch)
    if axis == 0:
        pos, ext = (piece.x + shift, piece.y, cz), (length / 2, piece.hy, thick / 2)
        quat = p.getQuaternionFromEuler((0.0, -sign * pitch, 0.0))
    else:
        pos, ext = (piece.x, piece.y + shift, cz), (piece.hx, length / 2, thick / 2)
        quat = p.getQuaternionFromEuler((sign * pitch, 0.0, 0.0))
    bodies = [_box(client, pos, ext, rgba, quat)]
    if piece.base_m > 0.0:  # a ramp between two terraces stands on a block up to its foot's height
        h = piece.base_m / 2
        bodies.append(_box(client, (piece.x, piece.y, h), (piece.hx, piece.hy, h), rgba))
    return bodies


def _box(client, pos, half, rgba, quat=(0.0, 0.0, 0.0, 1.0)) -> int:
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=client)
    return p.createMultiBody(0, -1, vis, pos, quat, physicsClientId=client)
