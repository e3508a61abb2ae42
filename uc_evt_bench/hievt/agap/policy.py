"""The AGAP policy at inference: aligner → LSTM (state carried over the episode) → actor mode; policy files."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import torch

from uc_evt_bench.atomic_write import save_torch_atomically
from uc_evt_bench.hievt.agap.config import AGAPConfig
from uc_evt_bench.hievt.agap.control_weights import ControlWeights, gather_control_weights
from uc_evt_bench.hievt.agap.fused_convs import fused_conv_relus
from uc_evt_bench.hievt.agap.inputs import LastSeen, grey, network_input, network_input_nhwc
from uc_evt_bench.hievt.agap.networks import RecurrentTrunk, TanhGaussianActor
from uc_evt_bench.hievt.agap.packed_conv import conv_relu, packed_conv_relu
from uc_evt_bench.hievt.agap.packed_lstm import lstm_step, packed_lstm_step
from uc_evt_bench.hievt.agap.scripted_tail import scripted_tail, tail_reference
from uc_evt_bench.hievt.agap.storage import stored_state, widened_state

POLICY_FORMAT = "agap-policy-v1"
# v1 plus int8 entries (``uc_evt_bench.hievt.agap.storage``): written for int8 files only, so that a reader of v1
# alone refuses them by name
POLICY_FORMAT_INT8 = "agap-policy-v2"


class AGAPPolicy:
    """``reset()`` at an episode start, then ``act(mask, goal_box)`` each step → ``[linear, angular]`` in [-1, 1]."""

    def __init__(self, cfg: AGAPConfig, trunk: RecurrentTrunk, actor: TanhGaussianActor,
                 training: dict | None = None):
        self.cfg, self.trunk, self.actor = cfg, trunk, actor
        # How the weights were made ({"update": u, "config": TrainConfig.to_dict()}), kept in the file so a
        # shipped variant can be told from its file; None for files written before session 15.
        self.training = training
        self._packed: dict[int, tuple] = {}  # id(module) -> (what it was made for, its packing or None)
        self._control_weights: ControlWeights | None = None  # what the control step reads, gathered once
        self.reset()

    def reset(self) -> None:
        self._state = None
        memory = self.cfg.memory_input
        self._last_seen = None if memory == "none" else LastSeen(turned=memory == "last-seen-turned")

    @torch.inference_mode()
    def act(self, mask: np.ndarray, goal_box, deterministic: bool = True) -> np.ndarray:
        """``mask``: the env's (S, S, 3) uint8 mask; ``goal_box``: the spatial goal (cx, cy, w, h), normalised."""
        goal_input, g = self.cfg.goal_input, grey(mask)
        seen = None if self._last_seen is None else self._last_seen.update(g)
        if not deterministic:
            seen_t = None if seen is None else (torch.tensor(seen[0])[None, None], torch.tensor(seen[1])[None, None])
            x, goal = network_input(goal_input, torch.from_numpy(g)[None, None],
                                    torch.as_tensor(goal_box, dtype=torch.float32)[None, None], self.cfg.mask_input,
                                    seen_t)
            _, h, self._state = self.trunk(x, self._state, goal)
            action, _ = self.actor(h[0, 0], deterministic=False)
            return self._executed(self._env_command(action.numpy()))
        # The control-loop path: one frame, the actor's mode, no log-probability.
        x, goal = network_input_nhwc(goal_input, mask, goal_box, self.cfg.mask_input, seen, grey_mask=g)
        goal = None if goal is None else torch.from_numpy(goal)[None]
        action = self._control_step(torch.from_numpy(x).permute(0, 3, 1, 2), goal)  # channels_last's layout, no copy
        return self._executed(self._env_command(action.numpy()))

    def _executed(self, action: np.ndarray) -> np.ndarray:
        """``action``, which the env is taken to execute: a turned last-seen box follows its turn command."""
        if self._last_seen is not None:
            self._last_seen.turn(action[1])
        return action

    def _control_step(self, frames: torch.Tensor, goal: torch.Tensor | None) -> torch.Tensor:
        """The trunk's and the actor's forward pass on one frame, (1, P, S, S) → the actor's tanh'd mean (A,), the
        LSTM's state carried: the same kernels on the same tensors as the modules', so the same bits
        (tests/agap/test_inference_path.py), less the modules' Python and per-call setup around them
        (``scripts/bench_agap.py --against-modules`` times both): the convolutions compiled once by oneDNN Graph
        (``fused_convs``), else each packed once (``packed_conv``); the rest one TorchScript graph
        (``scripted_tail``), else Python with the LSTM's weights packed once (``packed_lstm``)."""
        read = self._control_weights
        if read is None or not read.current(self.trunk, self.actor):
            read = self._control_weights = gather_control_weights(self.trunk, self.actor)
        fused = self._packed_for(read.cnn, read.conv_weights, frames,
                                 lambda _, like: fused_conv_relus(read.convs, like))
        if fused is None:
            conv1, conv2 = read.convs
            hidden = self._conv_relu(conv2, self._conv_relu(conv1, frames))
        else:
            hidden = fused(frames)
        lstm, fc, actor = read.lstm, read.fc, read.actor_net
        if self._state is None:  # nn.LSTM's own start: zeros
            zeros = hidden.new_zeros(lstm.num_layers, 1, lstm.hidden_size)
            self._state = (zeros, zeros)
        goal_dim = None if goal is None else goal.shape[-1]
        tail = self._packed_for(actor, read.tail_weights, hidden,
                                lambda _, like: scripted_tail(fc, lstm, actor, self.cfg.action_dim, like, goal_dim))
        if tail is None:
            action, self._state = tail_reference(fc, self._lstm_step, actor, self.cfg.action_dim, hidden, goal,
                                                 self._state)
        else:
            action, self._state = tail(hidden, goal, self._state)
        return action

    def _conv_relu(self, conv: torch.nn.Conv2d, x: torch.Tensor) -> torch.Tensor:
        """``relu(conv(x))``, by a packed convolution (``packed_conv``) where it gives ``F.conv2d``'s bits."""
        packed = self._packed_for(conv, [p for p in (conv.weight, conv.bias) if p is not None], x, packed_conv_relu)
        return conv_relu(conv, x) if packed is None else packed(x)

    def _lstm_step(self, x: torch.Tensor, state: tuple) -> tuple[torch.Tensor, tuple]:
        """``nn.LSTM.forward``'s own call (``torch.lstm``), by a packed step (``packed_lstm``) where it gives its
        bits."""
        lstm = self.trunk.lstm
        packed = self._packed_for(lstm, lstm._flat_weights, x, packed_lstm_step)
        return lstm_step(lstm, x, state) if packed is None else packed(x, state)

    def _packed_for(self, module: torch.nn.Module, weights: list, like: torch.Tensor, make):
        """``make(module, like)``: a packing of ``module``'s weights for inputs laid out as ``like``, or None; made
        again once the weights change (a training run's evaluations change them in place after each update) or the
        input's layout does."""
        # a weight's data assigned anew (``module.double()``) keeps its version: its data pointer tells
        key = (tuple((id(w), w._version, w.data_ptr()) for w in weights), like.shape, like.stride())
        made = self._packed.get(id(module))
        if made is None or made[0] != key:
            made = self._packed[id(module)] = (key, make(module, like))
        return made[1]

    def _env_command(self, action: np.ndarray) -> np.ndarray:
        """The actor's action in the env's units (``AGAPConfig.action_scale``)."""
        if self.cfg.action_scale == 1.0:
            return action.astype(np.float32)
        # numpy's float32 quotient and clip, in Python floats (a third of the time): the quotient of two float32
        # numbers in double, rounded once to float32, is the float32 quotient (53 bits > 2 x 24 + 2), and a
        # clip to -1 and 1 commutes with that rounding (tests/agap/test_inference_path.py)
        scale = float(np.float32(self.cfg.action_scale))
        return np.array([min(max(v / scale, -1.0), 1.0) for v in action.tolist()], np.float32)

    def to_dict(self, storage: str = "float32") -> dict:
        """The policy file's contents, its weights stored as ``storage`` (one of ``storage.STORAGES``; see
        ``save``)."""
        from dataclasses import asdict

        out = {"format": POLICY_FORMAT_INT8 if storage == "int8" else POLICY_FORMAT, "config": asdict(self.cfg),
               "trunk": stored_state(self.trunk.state_dict(), storage),
               "actor": stored_state(self.actor.state_dict(), storage)}
        if self.training is not None:
            out["training"] = self.training
        return out

    def save(self, path: str | Path, storage: str = "float32") -> None:
        """Write the policy file. ``"float16"`` rounds the weights once and halves the file; ``"int8"`` rounds each
        weight matrix to 255 levels per output row and quarters it (``uc_evt_bench.hievt.agap.storage``).
        Loading widens them back to float32, so a rounded policy acts the same on every load. It is a different
        policy from the float32 one, though: evaluate the file you ship."""
        save_torch_atomically(path, self.to_dict(storage))  # a kill mid-save leaves the old file

    @classmethod
    def from_dict(cls, d: dict) -> "AGAPPolicy":
        if d.get("format") not in (POLICY_FORMAT, POLICY_FORMAT_INT8):
            raise ValueError(f"not an AGAP policy file (format {d.get('format')!r}, expected {POLICY_FORMAT!r} "
                             f"or {POLICY_FORMAT_INT8!r})")
        cfg = AGAPConfig(**d["config"])
        trunk, actor = RecurrentTrunk(cfg), TanhGaussianActor(cfg)
        trunk.load_state_dict(widened_state(d["trunk"]))  # copies into the float32 parameters
        actor.load_state_dict(widened_state(d["actor"]))
        return cls(cfg, trunk.eval(), actor.eval(), training=d.get("training"))


def load_policy(path: str | Path) -> AGAPPolicy:
    """A policy file written by ``AGAPPolicy.save`` (or a training checkpoint's ``policy`` entry), weights only."""
    try:
        d = torch.load(path, map_location="cpu", weights_only=True)
    except (RuntimeError, EOFError, pickle.UnpicklingError) as e:  # not a torch file, or not weights only
        # torch's own message runs on for lines and suggests weights_only=False, which a policy file never needs
        raise ValueError(f"{path}: not a policy file of AGAPPolicy.save or a training checkpoint (torch.load with "
                         f"weights_only=True: {type(e).__name__})") from None
    if not isinstance(d, dict):
        raise ValueError(f"{path}: not a policy file of AGAPPolicy.save or a training checkpoint (holds a "
                         f"{type(d).__name__})")
    return AGAPPolicy.from_dict(d.get("policy", d))


def load_control_policy(path: str | Path) -> AGAPPolicy:
    """``load_policy`` for an agent's control loop, with torch held to one thread: one control step is too small
    to split across threads, and extra threads only fight the runner's other worker processes for the cores."""
    torch.set_num_threads(1)
    return load_policy(path)
