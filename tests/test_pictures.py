"""uc_evt_bench.pictures: a palette PNG holding exactly a frame's colours when it has at most 256, else RGB."""

import numpy as np
import pytest
from PIL import Image

from uc_evt_bench.pictures import picture_image, save_picture


def test_a_frame_of_three_colours_is_a_palette_png_with_the_same_pixels(tmp_path):
    rgb = np.zeros((4, 6, 3), np.uint8)
    rgb[:, 2:4] = (255, 0, 0)
    rgb[1, 5] = (10, 20, 30)
    path = save_picture(tmp_path / "three.png", rgb)
    with Image.open(path) as image:
        assert image.mode == "P" and len(image.getcolors()) == 3
        np.testing.assert_array_equal(np.asarray(image.convert("RGB")), rgb)


def test_a_frame_of_257_colours_stays_rgb_with_the_same_pixels(tmp_path):
    rgb = np.zeros((1, 257, 3), np.uint8)
    rgb[0, :, 0] = np.arange(257) % 256  # 256 reds ...
    rgb[0, 256, 1] = 1  # ... and (0, 1, 0): 257 colours, one more than a palette holds
    assert picture_image(rgb).mode == "RGB"
    with Image.open(save_picture(tmp_path / "many.png", rgb)) as image:
        np.testing.assert_array_equal(np.asarray(image.convert("RGB")), rgb)


def test_a_frame_that_is_not_rgb_uint8_is_refused():
    with pytest.raises(ValueError, match=r"expected an \(H, W, 3\) uint8 RGB frame, got float64 of shape \(2, 2, 3\)"):
        picture_image(np.zeros((2, 2, 3)))
