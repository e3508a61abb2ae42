"""The control loop's scripted tail (FC 256, the packed LSTM step, the actor's mode in one TorchScript graph) gives
the policy's Python path's bits, refuses what it was not made for, and leaves the fusion switch as it found it (that
the policy makes it again once the weights change: test_inference_path.py)."""

import pytest
import torch

from uc_evt_bench.hievt.agap.config import AGAPConfig
from uc_evt_bench.hievt.agap.networks import RecurrentTrunk, TanhGaussianActor
from uc_evt_bench.hievt.agap.packed_lstm import lstm_step
from uc_evt_bench.hievt.agap.policy import load_policy
from uc_evt_bench.hievt.agap.scripted_tail import scripted_tail, tail_reference
from uc_evt_bench.hievt.agent import DEFAULT_WEIGHTS

needs_onednn = pytest.mark.skipif(not torch.backends.mkldnn.is_available(), reason="this torch has no oneDNN")
HIDDEN = (1, 32, 6, 6)  # the second convolution's output of a 64 x 64 frame, laid out channels-last
NHWC = (1152, 1, 192, 32)


def _modules(goal_input: str):
    if goal_input == "image":
        policy = load_policy(DEFAULT_WEIGHTS)
        trunk, actor = policy.trunk, policy.actor
    else:
        torch.manual_seed(0)
        cfg = AGAPConfig(goal_input=goal_input)
        trunk, actor = RecurrentTrunk(cfg).eval(), TanhGaussianActor(cfg).eval()
    return trunk.aligner.cnn[5], trunk.lstm, actor.net


def _hidden(generator: torch.Generator) -> torch.Tensor:
    # ReLU outputs: a third of them 0, the rest up to a few units, laid out as the compiled convolutions give them
    values = torch.relu(torch.randn(HIDDEN, generator=generator) * 2.0 - 0.8)
    return torch.empty_strided(HIDDEN, NHWC).copy_(values)


@needs_onednn
@pytest.mark.parametrize("goal_input", ["image", "vector"])
def test_the_scripted_tail_gives_the_python_paths_bits_over_an_episode(goal_input):
    fc, lstm, actor = _modules(goal_input)
    goal_dim = 4 if goal_input == "vector" else None
    tail = scripted_tail(fc, lstm, actor, 2, torch.empty_strided(HIDDEN, NHWC), goal_dim)
    assert tail is not None  # TorchScript's graph is taken on this CPU

    def modules_lstm(x, state):
        return lstm_step(lstm, x, state)

    generator = torch.Generator().manual_seed(11)
    zeros = torch.zeros(1, 1, 64)
    expected_state = scripted_state = (zeros, zeros)
    with torch.inference_mode():
        for _ in range(300):  # the state carried, as over an episode: a bit that parts once would stay parted
            hidden = _hidden(generator)
            goal = None if goal_dim is None else torch.rand(1, 4, generator=generator)
            expected, expected_state = tail_reference(fc, modules_lstm, actor, 2, hidden, goal, expected_state)
            action, scripted_state = tail(hidden, goal, scripted_state)
            assert torch.equal(action, expected) and action.shape == (2,)
            assert all(torch.equal(a, b) and a.shape == b.shape for a, b in zip(scripted_state, expected_state))


@needs_onednn
def test_a_scripted_tail_refuses_inputs_it_was_not_made_for():
    fc, lstm, actor = _modules("image")
    assert scripted_tail(fc, lstm, actor, 2, torch.zeros(2, 32, 6, 6), None) is None  # two frames
    assert scripted_tail(fc, lstm, actor, 2, torch.zeros(1, 32, 5, 5), None) is None  # not FC 256's 1152 inputs
    tail = scripted_tail(fc, lstm, actor, 2, torch.zeros(HIDDEN), None)
    zeros = torch.zeros(1, 1, 64)
    with torch.inference_mode():
        for state in [(torch.zeros(1, 2, 64), torch.zeros(1, 2, 64)),  # two sequences' state
                      (zeros, torch.zeros(1, 64, 2).transpose(1, 2))]:  # a cell state not laid out contiguously
            with pytest.raises(torch.jit.Error, match="takes one frame and h, c"):  # the graph's own raise
                tail(torch.zeros(HIDDEN), None, state)
        with pytest.raises(torch.jit.Error, match="takes one frame"):
            tail(torch.zeros(2, 32, 6, 6), None, (zeros, zeros))


@needs_onednn
@pytest.mark.parametrize("was_on", [False, True])
def test_the_fusion_switch_is_left_as_it_was(was_on):
    fc, lstm, actor = _modules("image")
    before = torch.jit.onednn_fusion_enabled()
    torch.jit.enable_onednn_fusion(was_on)
    try:
        # warmed up with the switch off: oneDNN Graph's matrix product would round otherwise (fused_convs)
        assert scripted_tail(fc, lstm, actor, 2, torch.zeros(HIDDEN), None) is not None
        assert torch.jit.onednn_fusion_enabled() is was_on
    finally:
        torch.jit.enable_onednn_fusion(before)


def test_a_float64_lstm_is_left_to_the_python_path():
    fc, lstm, actor = _modules("image")
    assert scripted_tail(fc, lstm.double(), actor, 2, torch.zeros(HIDDEN), None) is None


def test_without_the_source_to_script_the_tail_is_left_to_the_python_path(monkeypatch):
    def no_source(_module):  # what inspect raises in an app frozen without its .py files
        raise OSError("could not get source code")

    monkeypatch.setattr(torch.jit, "script", no_source)
    fc, lstm, actor = _modules("image")
    assert scripted_tail(fc, lstm, actor, 2, torch.zeros(HIDDEN), None) is None
