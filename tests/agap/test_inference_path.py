"""The control-loop path of AGAPPolicy.act gives exactly the actions of the training-time forward pass."""

import numpy as np
import pytest
import torch

from uc_evt_bench.hievt.agap.config import AGAPConfig
from uc_evt_bench.hievt.agap.inputs import (goal_plane, goal_plane_np, grey, last_seen, network_input,
                                            network_input_nhwc, network_input_np)
from uc_evt_bench.hievt.agap.networks import RecurrentTrunk, TanhGaussianActor, channels_last
from uc_evt_bench.hievt.agap.policy import AGAPPolicy, load_control_policy, load_policy
from uc_evt_bench.hievt.agent import DEFAULT_WEIGHTS


def test_numpy_goal_plane_marks_the_same_pixels():
    rng = np.random.default_rng(0)
    # random boxes, and boxes on the pixels' edges and centres (k / 128), where a rounding would tip a pixel
    boxes = np.concatenate([rng.uniform(-0.2, 1.2, (300, 4)), rng.integers(-4, 132, (300, 4)) / 128]).astype(np.float32)
    for box in boxes:
        assert np.array_equal(goal_plane(torch.tensor(box), 64).numpy(), goal_plane_np(box, 64))
    # a box over pixel columns 24..39 and rows 16..47: centres (k + 0.5) / 64 inside |c - 0.5| <= 0.125 / 0.25
    plane = goal_plane_np((0.5, 0.5, 0.25, 0.5), 64)
    assert plane.sum() == 16 * 32 and plane[16, 24] == 1 and plane[15, 24] == 0 and plane[16, 23] == 0


def test_one_frames_grey_is_the_batch_formula_for_every_colour():
    colours = np.stack(np.meshgrid(*[np.arange(256, dtype=np.uint8)] * 3, indexing="ij"), -1).reshape(4096, 4096, 3)
    one_frame, batch = grey(colours), grey(colours[None])[0]  # cv2's weighted sum; the uint16 formula
    np.testing.assert_array_equal(one_frame, batch)
    # by hand: (77 r + 150 g + 29 b) >> 8; white stays 255, (96, 110, 124) is (7392 + 16500 + 3596) >> 8 = 107
    assert one_frame.dtype == np.uint8 and one_frame[4095, 4095] == 255 and one_frame[0, 0] == 0
    assert grey(np.array([[[96, 110, 124]]], np.uint8))[0, 0] == 107


@pytest.mark.parametrize("mask_input", ["categories", "target"])
def test_the_control_loops_mask_plane_is_each_grey_levels_quotient(mask_input):
    mask = np.repeat(np.arange(256, dtype=np.uint8), 16).reshape(64, 64, 1).repeat(3, axis=2)  # grey (v, v, v) is v
    assert np.array_equal(grey(mask).ravel(), np.repeat(np.arange(256), 16))
    plane = network_input_np("image", mask, (0.5, 0.5, 0.25, 0.5), mask_input)[0][0]
    if mask_input == "categories":  # numpy's float32 quotient of each level, as the training data's mask_plane
        expected = np.divide(grey(mask), np.float32(255.0), dtype=np.float32)
    else:  # 1 on the target's white, 0 on every other level
        expected = (grey(mask) == 255).astype(np.float32)
    np.testing.assert_array_equal(plane, expected)
    torch_x, _ = network_input("image", torch.from_numpy(grey(mask))[None, None],
                               torch.tensor([[[0.5, 0.5, 0.25, 0.5]]]), mask_input)
    torch_plane = torch_x[0, 0, 0].numpy()  # the training data's mask_plane
    np.testing.assert_array_equal(plane, torch_plane)
    assert plane[0, 0] == 0 and plane[-1, -1] == 1 and (mask_input == "target" or plane[32, 0] == np.float32(128 / 255))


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


@pytest.mark.parametrize("goal_input, seen, planes", [("none", None, 1), ("vector", ((0.3, 0.6, 0.1, 0.2), 0.5), 2),
                                                     ("image", None, 2), ("image", ((0.3, 0.6, 0.1, 0.2), 0.5), 3)])
def test_the_control_loops_input_is_the_planes_laid_out_channels_last_without_a_copy(goal_input, seen, planes):
    mask = np.random.default_rng(2).integers(0, 256, (64, 64, 3), dtype=np.uint8)
    box = (0.5, 0.5, 0.25, 0.5)
    nhwc, _ = network_input_nhwc(goal_input, mask, box, seen=seen)
    frames = torch.from_numpy(nhwc).permute(0, 3, 1, 2)
    planes_np = np.ascontiguousarray(network_input_np(goal_input, mask, box, seen=seen)[0])
    expected = channels_last(torch.from_numpy(planes_np)[None])
    assert frames.shape == (1, planes, 64, 64)
    assert torch.equal(frames, expected) and frames.stride() == expected.stride()  # the kernels the records ran
    if seen is not None:  # the last-seen plane at its value: centres (k + 0.5) / 64 within 0.05 of 0.3 are columns
        # 16..21, within 0.1 of 0.6 rows 32..44 (row 31's centre 0.4922 is 0.1078 off)
        plane = frames[0, -1]
        assert plane.sum() == 6 * 13 * 0.5 and plane[32, 16] == plane[44, 21] == 0.5
        assert plane[31, 16] == plane[45, 21] == plane[32, 15] == plane[44, 22] == 0


def _policy(goal_input: str, mask_input: str = "categories") -> AGAPPolicy:
    """The shipped weights for the paper's image goal; a seeded fresh network for the other inputs."""
    if goal_input == "image" and mask_input == "categories":
        return load_policy(DEFAULT_WEIGHTS)
    cfg = AGAPConfig(goal_input=goal_input, mask_input=mask_input)
    torch.manual_seed(0)
    return AGAPPolicy(cfg, RecurrentTrunk(cfg).eval(), TanhGaussianActor(cfg).eval())


@pytest.mark.parametrize("goal_input, mask_input", [("image", "categories"), ("vector", "categories"),
                                                    ("none", "categories"), ("image", "target")])
def test_fast_path_equals_the_training_forward_pass(goal_input, mask_input):
    policy = _policy(goal_input, mask_input)
    rng = np.random.default_rng(1)
    masks = (rng.random((12, 64, 64, 3)) * 255).astype(np.uint8)
    masks[:4, 20:30, 30:36] = 255  # the target in view for four steps, then gone (the last-seen plane fades)
    boxes = [(0.5, 0.55, 0.1, 0.3 + 0.02 * k) for k in range(12)]
    policy.reset()
    fast = [policy.act(m, b) for m, b in zip(masks, boxes)]
    policy.reset()
    # the shipped policy reads the last-seen plane too (memory_input "last-seen"): the data's boxes and values
    seen_box, seen_value = last_seen(grey(masks))
    for k, (m, b, a) in enumerate(zip(masks, boxes, fast)):
        seen = None if policy.cfg.memory_input == "none" else (torch.from_numpy(seen_box[k])[None, None],
                                                                torch.from_numpy(seen_value[k:k + 1])[None])
        x, goal = network_input(goal_input, torch.from_numpy(grey(m))[None, None],
                                torch.tensor(b, dtype=torch.float32)[None, None], mask_input, seen)
        with torch.no_grad():
            _, h, policy._state = policy.trunk(x, policy._state, goal)
            slow, _ = policy.actor(h[0, 0], deterministic=True)
        # in the env's units: the shipped policy learnt the teacher's commands times 0.9 (tests/hievt/test_agent.py)
        np.testing.assert_array_equal(a, policy._env_command(slow.numpy()))


def test_the_target_only_input_keeps_the_targets_pixels_and_drops_every_other_category():
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[10:20, 30:34] = 255  # the target: 40 pixels
    mask[40:50, 0:64] = (120, 120, 120)  # a wall (grey 119): gone from the target-only plane
    mask[20, 30] = (255, 255, 254)  # not quite white (grey 254) is not the target
    x, _ = network_input_np("image", mask, (0.5, 0.5, 0.25, 0.5), "target")
    assert x[0].sum() == 40 and x[0][10, 30] == 1.0 and x[0][45, 5] == 0.0 and x[0][20, 30] == 0.0
    torch_x, _ = network_input("image", torch.from_numpy(grey(mask))[None, None],
                               torch.tensor([[[0.5, 0.5, 0.25, 0.5]]]), "target")
    np.testing.assert_array_equal(torch_x[0, 0].numpy(), x)
    with pytest.raises(ValueError, match="mask_input must be one of"):
        AGAPConfig(mask_input="rgb")


def test_a_target_only_policy_reloads_as_one_and_ignores_the_scene(tmp_path):
    policy = _policy("image", "target")
    policy.save(tmp_path / "p.pt")
    reloaded = load_policy(tmp_path / "p.pt")
    assert reloaded.cfg.mask_input == "target"
    target_only = np.zeros((64, 64, 3), np.uint8)
    target_only[20:40, 30:36] = 255
    with_walls = target_only.copy()
    with_walls[45:64] = (120, 120, 120)
    box = (0.5, 0.5, 0.1, 0.3)
    actions = []
    for mask in (target_only, with_walls):
        reloaded.reset()
        actions.append(reloaded.act(mask, box))
    np.testing.assert_array_equal(actions[0], actions[1])
    categories = _policy("image")  # the shipped policy sees the walls
    categories.reset()
    a0 = categories.act(target_only, box)
    categories.reset()
    assert not np.array_equal(a0, categories.act(with_walls, box))


def test_an_agents_policy_runs_on_one_torch_thread_and_acts_as_the_file_says():
    threads = torch.get_num_threads()
    try:
        torch.set_num_threads(2)
        policy = load_control_policy(DEFAULT_WEIGHTS)
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(threads)
    plain, mask, box = load_policy(DEFAULT_WEIGHTS), np.zeros((64, 64, 3), np.uint8), (0.5, 0.5, 0.1, 0.3)
    mask[20:40, 30:36] = 255
    np.testing.assert_array_equal(policy.act(mask, box), plain.act(mask, box))


def _scaled_in_place(weight: torch.Tensor) -> None:  # a training step: the same tensor, its version counted
    weight.mul_(1.5)


def _scaled_data(weight: torch.Tensor) -> None:  # the tensor's data replaced, as Module._apply does: same version
    weight.data = weight.data * 1.5


@pytest.mark.parametrize("weights, change", [
    (lambda policy: policy.trunk.aligner.cnn[0].weight, _scaled_in_place),  # the compiled convolutions'
    (lambda policy: policy.trunk.lstm.weight_hh_l0, _scaled_in_place),  # the scripted tail's packed LSTM
    (lambda policy: policy.trunk.aligner.cnn[5].weight, _scaled_in_place),  # the scripted tail's FC 256
    (lambda policy: policy.actor.net[2].weight, _scaled_in_place),  # the scripted tail's actor
    (lambda policy: policy.trunk.lstm.weight_ih_l0, _scaled_data)], ids=["convolution", "lstm", "fc", "actor", "data"])
def test_the_policy_packs_its_weights_again_once_they_change(weights, change):
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[20:40, 28:36] = 255
    box = (0.5, 0.6, 0.2, 0.4)
    policy, fresh = load_policy(DEFAULT_WEIGHTS), load_policy(DEFAULT_WEIGHTS)
    policy.act(mask, box)  # packs the weights as they are
    with torch.no_grad():
        for model in (policy, fresh):
            change(weights(model))
    policy.reset()
    # two steps: from the zero state the recurrent weights have nothing to act on until the second
    expected = [fresh.act(mask, box) for _ in range(2)]
    np.testing.assert_array_equal([policy.act(mask, box) for _ in range(2)], expected)
    reference = load_policy(DEFAULT_WEIGHTS)
    assert not np.array_equal([reference.act(mask, box) for _ in range(2)], expected)  # the change matters


def test_the_env_command_is_numpys_float32_quotient_and_clip():
    policy = load_policy(DEFAULT_WEIGHTS)  # action_scale 0.9
    rng = np.random.default_rng(3)
    scale = np.float32(0.9)
    # tanh's outputs, and the float32 numbers either side of where the quotient reaches 1 and of the clip's bounds
    edges = np.array([scale, -scale, 1.0, -1.0, 0.0], np.float32)
    near = [np.nextafter(edges, np.float32(2)), np.nextafter(edges, np.float32(-2)), edges, np.float32([0])]
    actions = np.concatenate([rng.uniform(-1, 1, 20000).astype(np.float32), *near]).reshape(-1, 2)
    assert actions.dtype == np.float32  # as tanh gives them: a float64 action would be divided in float64
    for action in actions:
        expected = np.clip(action / policy.cfg.action_scale, -1.0, 1.0).astype(np.float32)  # numpy's NEP 50 float32
        np.testing.assert_array_equal(policy._env_command(action), expected)
    # by hand: 0.45 / 0.9 is 0.5 once rounded to float32; 0.95 / 0.9 clips to 1
    np.testing.assert_array_equal(policy._env_command(np.float32([0.45, -0.95])), np.float32([0.5, -1.0]))


def _new_parameter(policy: AGAPPolicy, weight: torch.Tensor) -> None:
    policy.actor.net[2].weight = torch.nn.Parameter(weight)


def _new_layer(policy: AGAPPolicy, weight: torch.Tensor) -> None:
    layer = policy.actor.net[2]
    new = torch.nn.Linear(layer.in_features, layer.out_features)
    with torch.no_grad():
        new.weight.copy_(weight)
        new.bias.copy_(layer.bias)
    policy.actor.net[2] = new


@pytest.mark.parametrize("assign", [_new_parameter, _new_layer])
def test_the_policy_reads_a_parameter_or_module_assigned_after_its_first_step(assign):
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[20:40, 28:36] = 255
    box = (0.5, 0.6, 0.2, 0.4)
    policy, fresh = load_policy(DEFAULT_WEIGHTS), load_policy(DEFAULT_WEIGHTS)
    policy.act(mask, box)  # gathers and packs the modules as they are
    for model in (policy, fresh):
        assign(model, model.actor.net[2].weight.detach() * 1.5)
    fresh.reset()
    policy.reset()
    expected = fresh.act(mask, box)
    np.testing.assert_array_equal(policy.act(mask, box), expected)
    assert not np.array_equal(load_policy(DEFAULT_WEIGHTS).act(mask, box), expected)  # the change matters


def test_the_shipped_policy_takes_the_compiled_convolutions_and_the_scripted_tail():
    policy = load_control_policy(DEFAULT_WEIGHTS)
    mask = np.zeros((64, 64, 3), np.uint8)
    policy.act(mask, (0.5, 0.6, 0.2, 0.4))
    compiled_convolutions = policy._packed[id(policy.trunk.aligner.cnn)][1]
    scripted_tail = policy._packed[id(policy.actor.net)][1]
    assert isinstance(compiled_convolutions, torch.jit.ScriptModule)  # oneDNN Graph's stack
    assert scripted_tail is not None  # FC 256, the LSTM and the actor in one graph


def test_the_python_path_acts_as_the_scripted_tail_where_there_is_none(monkeypatch):
    rng = np.random.default_rng(4)
    masks = (rng.random((12, 64, 64, 3)) * 255).astype(np.uint8)
    masks[:5, 20:30, 30:36] = 255  # the target in view, then gone
    box = (0.5, 0.55, 0.1, 0.3)
    scripted = load_policy(DEFAULT_WEIGHTS)
    expected = [scripted.act(m, box) for m in masks]
    monkeypatch.setattr("uc_evt_bench.hievt.agap.policy.scripted_tail", lambda *args: None)
    python_path = load_policy(DEFAULT_WEIGHTS)
    np.testing.assert_array_equal([python_path.act(m, box) for m in masks], expected)
    assert python_path._packed[id(python_path.actor.net)][1] is None  # it did take the Python path
    assert python_path._packed[id(python_path.trunk.lstm)][1] is not None  # with the LSTM's weights packed
