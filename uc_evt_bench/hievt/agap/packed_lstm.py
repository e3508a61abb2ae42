"""One LSTM step for the control loop with its weights reordered for oneDNN once, not on every call.

On CPU ``torch.lstm`` runs each layer through ``aten::mkldnn_rnn_layer``, which hands oneDNN the weights in torch's
layout; oneDNN reorders both matrices into its blocked one (``abdEc32e`` on AVX2) on every call, about 95 of the
≈ 200 µs the step takes (``ONEDNN_VERBOSE``). ``torch.ops.mkldnn._reorder_mkldnn_rnn_layer_weight`` (the packing
torch's own compiler uses for frozen LSTMs) does that reorder once; the same layer function then runs the same
oneDNN primitive on the same blocked weights, so the same bits. As with the packed convolutions, the packed step
is only used where it gives ``torch.lstm``'s bits on probe sequences, since a step that rounds otherwise would
part every recorded episode (docs/leaderboard.md, step 5).
"""

from __future__ import annotations

from typing import Callable

import torch

PROBES = 4  # random sequences on which the packed step must give torch.lstm's bits
PROBE_STEPS = 5  # steps in each, the state carried, as the control loop carries it

State = tuple[torch.Tensor, torch.Tensor]
LSTMStep = Callable[[torch.Tensor, State], tuple[torch.Tensor, State]]


def lstm_step(lstm: torch.nn.LSTM, x: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
    """``lstm(x, state)`` as ``nn.LSTM.forward`` calls it (``torch.lstm``, on CPU oneDNN's LSTM), less the checks
    around it: ``x`` (T, B, I), or (B, T, I) for a ``batch_first`` LSTM → (output, (h, c) each (1, B, H))."""
    out, h, c = torch.lstm(x, state, lstm._flat_weights, lstm.bias, lstm.num_layers, lstm.dropout, lstm.training,
                           lstm.bidirectional, lstm.batch_first)
    return out, (h, c)


def reordered_lstm_weights(lstm: torch.nn.LSTM, like: torch.Tensor) -> tuple[torch.Tensor, ...] | None:
    """``lstm``'s (weight_ih, weight_hh, bias_ih, bias_hh) for ``aten::mkldnn_rnn_layer`` on one step of one
    sequence, ``x`` (1, 1, I) as ``like``, the matrices reordered into oneDNN's blocked layout, every tensor a copy
    made now; None for inputs not so shaped, for an LSTM other than one float32 layer, forward, with biases (the
    policy's), or where this torch has no oneDNN or no such reorder."""
    plain = (lstm.num_layers == 1 and lstm.bias and not lstm.bidirectional and lstm.proj_size == 0
             and lstm.weight_ih_l0.dtype == torch.float32 and like.dtype == torch.float32
             and tuple(like.shape) == (1, 1, lstm.input_size))  # one step of one: batch_first is moot
    if not (plain and torch.backends.mkldnn.is_available()):
        return None
    with torch.inference_mode():
        try:
            weight_ih, weight_hh = torch.ops.mkldnn._reorder_mkldnn_rnn_layer_weight(
                lstm.weight_ih_l0.detach(), lstm.weight_hh_l0.detach(), lstm.hidden_size, False, True, False,
                list(like.shape))
        except (RuntimeError, NotImplementedError, AttributeError):  # a build without this oneDNN op
            return None
        return weight_ih, weight_hh, lstm.bias_ih_l0.detach().clone(), lstm.bias_hh_l0.detach().clone()


def packed_lstm_step(lstm: torch.nn.LSTM, like: torch.Tensor) -> LSTMStep | None:
    """``(x, state) -> lstm_step(lstm, x, state)`` for one step of one sequence, ``x`` (1, 1, I) and ``state`` (h, c)
    each (1, 1, H), its weights reordered once (:func:`reordered_lstm_weights`); None where they cannot be, or
    where it does not give :func:`lstm_step`'s bits on ``PROBES`` random sequences. The weights are read now: a
    later change to them needs a new one."""
    weights = reordered_lstm_weights(lstm, like)
    if weights is None:
        return None
    hidden = lstm.hidden_size
    shape, state_shape = like.shape, (1, 1, hidden)
    weight_ih, weight_hh, bias_ih, bias_hh = weights

    def run(x: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        # The layer op checks nothing: other shapes or strides corrupt memory rather than raise.
        if x.shape != shape or any(s.shape != state_shape for s in state) or not (
                x.is_contiguous() and state[0].is_contiguous() and state[1].is_contiguous()):
            raise ValueError(f"a packed LSTM step takes x {tuple(shape)} and h, c {state_shape}, contiguous; "
                             f"got {tuple(x.shape)}, {tuple(state[0].shape)}, {tuple(state[1].shape)}")
        # (input, weights, biases, h0, c0, reverse, batch_sizes, mode 2 = LSTM, hidden, layers, has_biases,
        # bidirectional, batch_first, train): torch.lstm's own call for its one layer
        out, h, c, _ = torch.ops.aten.mkldnn_rnn_layer(x, weight_ih, weight_hh, bias_ih, bias_hh, state[0][0],
                                                       state[1][0], False, [], 2, hidden, 1, True, False,
                                                       False, False)
        return out, (h[None], c[None])

    with torch.inference_mode():
        generator = torch.Generator().manual_seed(0)
        for _ in range(PROBES):
            state = tuple(torch.randn(state_shape, generator=generator) for _ in range(2))
            expected_state = packed_state = state
            for _ in range(PROBE_STEPS):
                x = torch.randn(shape, generator=generator) * 3.0  # FC 256's ReLU outputs reach a few units
                expected, expected_state = lstm_step(lstm, x, expected_state)
                out, packed_state = run(x, packed_state)
                same = torch.equal(expected, out) and expected.shape == out.shape and all(
                    torch.equal(a, b) and a.shape == b.shape for a, b in zip(expected_state, packed_state))
                if not same:
                    return None
    return run
