"""PNG files of rendered frames, as small as their pixels allow without changing one.

The env's renders are flat-shaded, so a picture of a scene holds a few hundred colours at most. With 256 or
fewer it is written as a palette PNG, the same pixels at about a fifth of an RGB file's bytes (session 51: the
docs' scene pictures, 24-43 KB each, became 5-7 KB), which matters because every picture a commit changes stays in
the repository's history for good; with more it is written as RGB.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

PALETTE_SIZE = 256


def picture_image(rgb: np.ndarray):
    """The Pillow image of an ``(H, W, 3)`` uint8 frame: mode ``P`` holding exactly its colours when it has at most
    256, else mode ``RGB``."""
    from PIL import Image

    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) uint8 RGB frame, got {rgb.dtype} of shape {rgb.shape}")
    colours, index = np.unique(rgb.reshape(-1, 3), axis=0, return_inverse=True)
    if len(colours) > PALETTE_SIZE:
        return Image.fromarray(rgb, "RGB")
    image = Image.fromarray(index.reshape(rgb.shape[:2]).astype(np.uint8), "P")
    image.putpalette(colours.astype(np.uint8).ravel().tolist())
    return image


def save_picture(path: str | Path, rgb: np.ndarray) -> Path:
    """Write ``rgb`` to ``path`` as a PNG (palette or RGB, see :func:`picture_image`); returns the path."""
    path = Path(path)
    picture_image(rgb).save(path, format="PNG", optimize=True)
    return path
