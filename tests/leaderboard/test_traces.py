"""The goal-switch distance, worked by hand."""

import math

import numpy as np
import pytest

from uc_evt_bench.leaderboard.traces import centre_distance_px, distance_series, switch_windows

# A person at rho 350 cm straight ahead: the focal length is 0.5 (90 deg field of view), the depth 3.5 m, so the
# box spans rows 0.5 - 0.5 * 0.75 / 3.5 = 0.39286 to 0.5 + 0.5 * 1.0 / 3.5 = 0.64286: centre (0.5, 0.51786).
GOAL_CY = 0.5 + 0.5 * (1.0 - 0.75) / 3.5 / 2


def test_distance_is_zero_on_the_goal_and_counts_pixels_of_the_mask():
    assert centre_distance_px([0.5, GOAL_CY, 0.1, 0.2], 350, 0, 64) == pytest.approx(0.0, abs=1e-9)
    # 10 px right and 2 px down on a 64-px mask: sqrt(100 + 4).
    assert centre_distance_px([0.5 + 10 / 64, GOAL_CY + 2 / 64, 0.1, 0.2], 350, 0, 64) == pytest.approx(math.sqrt(104))
    assert math.isnan(centre_distance_px(None, 350, 0, 64))


def episode(boxes, switches):
    n = len(boxes)
    return {"image_size": 64, "goal_rho": [350.0] * n, "goal_theta": [0.0] * n, "target_box": boxes,
            "switch_steps": switches}


def test_windows_around_switches_keep_only_whole_windows():
    boxes = [[0.5 + k / 64, GOAL_CY, 0.1, 0.2] for k in range(10)]  # k px right of the goal at step k
    ep = episode(boxes, [2, 5, 9])
    assert distance_series(ep) == pytest.approx(np.arange(10.0))
    windows = switch_windows(ep, before=1, after=2)  # step 9 has no 2 steps after it
    assert [w.tolist() for w in windows] == [pytest.approx([1, 2, 3, 4]), pytest.approx([4, 5, 6, 7])]
