"""The modules and weights the control step reads, gathered through the modules' attributes only when they may have
been assigned anew.

Reading them every step (``nn.Module.__getattr__`` for each of the trunk's and the actor's modules and weights)
cost a tenth of the step on this project's VMs (``scripts/bench_agap.py``). torch's global registration hooks
fire whenever any module in the process is given a parameter or a submodule (``module.weight = Parameter(...)``,
``sequential[0] = layer``, a parametrization); counting those calls says when a gathering may be out of date.
Weights changed in place (an optimizer step, ``load_state_dict``) keep their tensors: the packings' keys see those
by the tensors' versions (``AGAPPolicy._packed_for``).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch.nn.modules import module as torch_module

_assignments = 0  # parameters and submodules assigned to any module in this process since this module's import


def _count_assignment(*_args) -> None:
    global _assignments
    _assignments += 1


torch_module.register_module_parameter_registration_hook(_count_assignment)
torch_module.register_module_module_registration_hook(_count_assignment)


@dataclass(frozen=True, eq=False)
class ControlWeights:
    """What the control step reads from a policy's ``trunk`` and ``actor``, and when it was gathered."""

    trunk: torch.nn.Module
    actor: torch.nn.Module
    assignments: int  # the process's count of assignments when gathered
    cnn: torch.nn.Sequential
    convs: tuple[torch.nn.Conv2d, torch.nn.Conv2d]
    fc: torch.nn.Linear
    lstm: torch.nn.LSTM
    actor_net: torch.nn.Sequential
    conv_weights: tuple[torch.Tensor, ...]  # what the compiled convolutions are made from
    tail_weights: tuple[torch.Tensor, ...]  # what the scripted tail is made from: FC 256, the LSTM, the actor

    def current(self, trunk: torch.nn.Module, actor: torch.nn.Module) -> bool:
        """Still the modules' own: no module in the process was given a parameter or submodule since, and the
        policy holds the same trunk and actor."""
        return self.assignments == _assignments and self.trunk is trunk and self.actor is actor


def gather_control_weights(trunk: torch.nn.Module, actor: torch.nn.Module) -> ControlWeights:
    """A ``RecurrentTrunk``'s and a ``TanhGaussianActor``'s modules and weights, read through their attributes."""
    cnn, lstm, actor_net = trunk.aligner.cnn, trunk.lstm, actor.net
    conv1, _, conv2, _, _, fc, _ = cnn
    actor_in, _, actor_out = actor_net
    conv_weights = tuple(w for conv in (conv1, conv2) for w in (conv.weight, conv.bias) if w is not None)
    tail_weights = (fc.weight, fc.bias, *lstm._flat_weights, actor_in.weight, actor_in.bias, actor_out.weight,
                    actor_out.bias)
    return ControlWeights(trunk, actor, _assignments, cnn, (conv1, conv2), fc, lstm, actor_net, conv_weights,
                          tail_weights)
