"""The control-loop path of AGAPPolicy.act gives exactly the actions of the training-time forward pass."""

import numpy as np
import pytest
import torch

from uc_evt_bench.hievt.agap.config import AGAPConfig
from uc_evt_bench.hievt.agap.inputs import goal_plane, goal_plane_np, grey, network_input, network_input_np
from uc_evt_bench.hievt.agap.networks import RecurrentTrunk, TanhGaussianActor
from uc_evt_bench.hievt.agap.policy import AGAPPolicy, load_policy
from uc_evt_bench.hievt.agent import DEFAULT_WEIGHTS


def test_numpy_goal_plane_marks_the_same_pixels():
    rng = np.random.default_rng(0)
    for box in rng.uniform(0, 1, (100, 4)).astype(np.float32):
        assert np.array_equal(goal_plane(torch.tensor(box), 64).numpy(), goal_plane_np(box, 64))
    # a box over pixel columns 24..39 and rows 16..47: centres (k + 0.5) / 64 inside |c - 0.5| <= 0.125 / 0.25
    plane = goal_plane_np((0.5, 0.5, 0.25, 0.5), 64)
    assert plane.sum() == 16 * 32 and plane[16, 24] == 1 and plane[15, 24] == 0 and plane[16, 23] == 0


def test_control_loop_input_follows_each_new_goal_and_keeps_no_stale_plane():
    rng = np.random.default_rng(1)
    mask = rng.integers(0, 256, (64, 64, 3), dtype=np.uint8)
    boxes = [(0.5, 0.5, 0.25, 0.5), (0.3, 0.6, 0.1, 0.2), (0.5, 0.5, 0.25, 0.5), np.float32([0.7, 0.4, 0.2, 0.3])]
    for box in boxes:  # goals come back and come as float32: each time the plane of that box
        x, goal = network_input_np("image", mask, box)
        assert goal is None and x.dtype == np.float32 and x.flags.writeable
        assert np.array_equal(x, np.stack([grey(mask).astype(np.float32) / np.float32(255.0), goal_plane_np(box, 64)]))
        x[1] = 7.0  # a caller writing into its input must not change the next step's plane
    assert network_input_np("image", mask, boxes[0])[0][1].sum() == 16 * 32


def _policy(goal_input: str) -> AGAPPolicy:
    """The shipped weights for the paper's image goal; a seeded fresh network for the other goal inputs."""
    if goal_input == "image":
        return load_policy(DEFAULT_WEIGHTS)
    cfg = AGAPConfig(goal_input=goal_input)
    torch.manual_seed(0)
    return AGAPPolicy(cfg, RecurrentTrunk(cfg).eval(), TanhGaussianActor(cfg).eval())


@pytest.mark.parametrize("goal_input", ["image", "vector", "none"])
def test_fast_path_equals_the_training_forward_pass(goal_input):
    policy = _policy(goal_input)
    rng = np.random.default_rng(1)
    masks = (rng.random((12, 64, 64, 3)) * 255).astype(np.uint8)
    boxes = [(0.5, 0.55, 0.1, 0.3 + 0.02 * k) for k in range(12)]
    policy.reset()
    fast = [policy.act(m, b) for m, b in zip(masks, boxes)]
    policy.reset()
    for m, b, a in zip(masks, boxes, fast):
        x, goal = network_input(goal_input, torch.from_numpy(grey(m))[None, None],
                                torch.tensor(b, dtype=torch.float32)[None, None])
        with torch.no_grad():
            _, h, policy._state = policy.trunk(x, policy._state, goal)
            slow, _ = policy.actor(h[0, 0], deterministic=True)
        np.testing.assert_array_equal(a, slow.numpy())
