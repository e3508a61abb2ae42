"""Write the small procedural textures in ``envs_assets/textures`` (run once; the PNGs are committed).

Grey-scale patterns: a scene tints them with its colours, so a few files give many looks.
Usage: python scripts/make_textures.py
"""

from pathlib import Path

import cv2
import numpy as np

OUT = Path(__file__).resolve().parents[1] / "envs_assets" / "textures"
SIZE = 64


def patterns(rng: np.random.Generator) -> dict[str, np.ndarray]:
    y, x = np.mgrid[0:SIZE, 0:SIZE]
    checker = np.where(((x // 8) + (y // 8)) % 2 == 0, 235, 175)
    tiles = np.where((x % 16 < 1) | (y % 16 < 1), 120, 225)
    planks = 190 + 30 * np.sin(y / 3.0 + rng.uniform(0, 6, (SIZE, 1))) * (x % 21 > 0)
    stripes = np.where((x // 6) % 2 == 0, 230, 190)
    noise = cv2.GaussianBlur(rng.uniform(150, 250, (SIZE, SIZE)), (0, 0), 2.0)
    bricks = np.where((y % 10 < 1) | (((x + 8 * ((y // 10) % 2)) % 16) < 1), 130, 215)
    return {"checker": checker, "tiles": tiles, "planks": planks, "stripes": stripes, "noise": noise, "bricks": bricks}


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for name, img in patterns(np.random.default_rng(0)).items():
        cv2.imwrite(str(OUT / f"{name}.png"), np.clip(img, 0, 255).astype(np.uint8))
        print(OUT / f"{name}.png")


if __name__ == "__main__":
    main()
