"""The control step after the convolutions (FC 256 + ReLU, one packed LSTM step, the actor's mode) as one TorchScript
graph, so that its nine kernels run without Python between them.

After session 41 the step's kernels took about half of it; the rest was the Python around them, about 10 µs a torch
call on this project's VMs, where the small kernels' own work is a few µs (README, "One AGAP step"). The graph
calls the same aten functions on the same tensors as the policy's Python path: ``aten::linear`` (MKL's matrix
product), ``aten::relu``, ``aten::mkldnn_rnn_layer`` on the weights ``packed_lstm`` reorders and ``aten::tanh``, so
the same bits. TorchScript's executor could still rewrite the graph after its profiling runs (oneDNN Graph's fusion
or the CPU fuser, where a process switched them on: both round otherwise), so the graph is warmed up with oneDNN
Graph's switch off, as the process has it by default, and then used only where it gives :func:`tail_reference`'s
bits over probe sequences, since a kernel that rounds otherwise would part every recorded episode
(docs/leaderboard.md, step 5).
"""

from __future__ import annotations

import warnings
from typing import Callable, Optional

import torch
import torch.nn.functional as F
from torch.jit.frontend import FrontendError

from uc_evt_bench.hievt.agap.fused_convs import onednn_fusion
from uc_evt_bench.hievt.agap.packed_lstm import State, lstm_step, reordered_lstm_weights

PROBES = 4  # random sequences on which the graph must give tail_reference's bits
PROBE_STEPS = 5  # steps in each, the LSTM's state carried, as the control loop carries it
WARM_UP_CALLS = 3  # the profiling executor optimises the graph after its first calls: these run before the probes

Tail = Callable[[torch.Tensor, Optional[torch.Tensor], State], tuple[torch.Tensor, State]]


def tail_reference(fc: torch.nn.Linear, lstm: Callable[[torch.Tensor, State], tuple[torch.Tensor, State]],
                   actor: torch.nn.Sequential, action_dim: int, hidden: torch.Tensor, goal: torch.Tensor | None,
                   state: State) -> tuple[torch.Tensor, State]:
    """The convolutions' output ``hidden`` (1, C, H, W) [and the vector goal (1, 4)] → FC 256 + ReLU → one LSTM
    step ``lstm(x, state)`` (``packed_lstm.lstm_step`` or a packed step) → the actor's tanh'd mean (A,), and the
    new state: the policy's Python path, the modules' own kernels."""
    features = hidden.flatten(1)
    if goal is not None:  # the vector goal joins the features before FC 256 (GoalStateAligner.forward)
        features = torch.cat([features, goal.to(features.dtype)], dim=-1)
    z = F.relu(F.linear(features, fc.weight, fc.bias))
    h, state = lstm(z[None], state)
    actor_in, _, actor_out = actor
    mean = F.linear(F.relu(F.linear(h[0, 0], actor_in.weight, actor_in.bias)), actor_out.weight, actor_out.bias)
    return torch.tanh(mean[:action_dim]), state


class _Tail(torch.nn.Module):
    """:func:`tail_reference` with the LSTM's weights reordered, for one frame; every weight a copy made now."""

    def __init__(self, fc: torch.nn.Linear, lstm_weights: tuple[torch.Tensor, ...], actor: torch.nn.Sequential,
                 action_dim: int, lstm_dim: int):
        super().__init__()
        actor_in, _, actor_out = actor
        tensors = {"fc_weight": fc.weight, "fc_bias": fc.bias, "actor_in_weight": actor_in.weight,
                   "actor_in_bias": actor_in.bias, "actor_out_weight": actor_out.weight,
                   "actor_out_bias": actor_out.bias}
        for name, tensor in tensors.items():
            self.register_buffer(name, tensor.detach().clone())
        for name, tensor in zip(("weight_ih", "weight_hh", "bias_ih", "bias_hh"), lstm_weights):
            self.register_buffer(name, tensor)
        self.action_dim, self.lstm_dim = action_dim, lstm_dim

    def forward(self, hidden: torch.Tensor, goal: Optional[torch.Tensor], h0: torch.Tensor, c0: torch.Tensor):
        # The layer op checks nothing: other shapes or strides corrupt memory rather than raise (packed_lstm).
        state_shape = [1, 1, self.lstm_dim]
        if hidden.size(0) != 1 or list(h0.shape) != state_shape or list(c0.shape) != state_shape or not (
                h0.is_contiguous() and c0.is_contiguous()):
            raise ValueError("a scripted control step takes one frame and h, c (1, 1, H), contiguous")
        features = hidden.flatten(1)
        if goal is not None:
            features = torch.cat([features, goal.to(features.dtype)], dim=-1)
        z = torch.relu(F.linear(features, self.fc_weight, self.fc_bias))
        # torch.lstm's own call for its one layer, as packed_lstm makes it: (input, weights, biases, h0, c0, reverse,
        # batch_sizes, mode 2 = LSTM, hidden, layers, has_biases, bidirectional, batch_first, train)
        out, h, c, _ = torch.ops.aten.mkldnn_rnn_layer(z.unsqueeze(0), self.weight_ih, self.weight_hh, self.bias_ih,
                                                       self.bias_hh, h0[0], c0[0], False, [], 2, self.lstm_dim, 1,
                                                       True, False, False, False)
        hh = F.linear(out[0, 0], self.actor_in_weight, self.actor_in_bias)
        mean = F.linear(torch.relu(hh), self.actor_out_weight, self.actor_out_bias)
        return torch.tanh(mean[: self.action_dim]), h.unsqueeze(0), c.unsqueeze(0)


def scripted_tail(fc: torch.nn.Linear, lstm: torch.nn.LSTM, actor: torch.nn.Sequential, action_dim: int,
                  hidden_like: torch.Tensor, goal_dim: int | None) -> Tail | None:
    """``(hidden, goal, state) -> tail_reference(..., hidden, goal, state)`` for one frame's ``hidden`` shaped as
    ``hidden_like`` [and a (1, ``goal_dim``) goal], compiled once by TorchScript; None where the LSTM's weights
    cannot be reordered (``packed_lstm.reordered_lstm_weights``), where this torch cannot script it, or where it
    does not give :func:`tail_reference`'s bits over ``PROBES`` random sequences. The weights are read now: a later
    change to them needs a new one."""
    features = hidden_like[:1].flatten(1).shape[1] + (goal_dim or 0)
    if hidden_like.shape[0] != 1 or features != fc.in_features:
        return None
    lstm_weights = reordered_lstm_weights(lstm, torch.zeros(1, 1, fc.out_features))
    if lstm_weights is None:
        return None
    generator = torch.Generator().manual_seed(0)

    def probe_input() -> tuple[torch.Tensor, torch.Tensor | None]:
        hidden = torch.empty_strided(hidden_like.shape, hidden_like.stride()).copy_(
            torch.rand(hidden_like.shape, generator=generator) * 3.0)  # ReLU outputs of a few units
        return hidden, None if goal_dim is None else torch.rand(1, goal_dim, generator=generator)

    def modules_lstm(x: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        return lstm_step(lstm, x, state)

    state_shape = (1, 1, lstm.hidden_size)
    try:
        with onednn_fusion(False), torch.inference_mode(), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # torch.jit's deprecation warnings: see fused_convs
            graph = torch.jit.script(_Tail(fc, lstm_weights, actor, action_dim, lstm.hidden_size))
            zeros = torch.zeros(state_shape)
            for _ in range(WARM_UP_CALLS):
                graph(*probe_input(), zeros, zeros)
    except (RuntimeError, OSError, TypeError, AttributeError, NotImplementedError, FrontendError):
        # a torch without TorchScript, or an app without this module's source to script (OSError)
        return None

    def run(hidden: torch.Tensor, goal: torch.Tensor | None, state: State) -> tuple[torch.Tensor, State]:
        action, h, c = graph(hidden, goal, state[0], state[1])
        return action, (h, c)

    with torch.inference_mode():
        for _ in range(PROBES):
            state = tuple(torch.randn(state_shape, generator=generator) for _ in range(2))
            expected_state = scripted_state = state
            for _ in range(PROBE_STEPS):
                hidden, goal = probe_input()
                expected, expected_state = tail_reference(fc, modules_lstm, actor, action_dim, hidden, goal,
                                                          expected_state)
                action, scripted_state = run(hidden, goal, scripted_state)
                same = torch.equal(expected, action) and all(
                    torch.equal(a, b) and a.shape == b.shape for a, b in zip(expected_state, scripted_state))
                if not same:
                    return None
    return run
