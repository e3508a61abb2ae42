"""The aligner's convolutions + ReLUs for the control loop, compiled once by oneDNN Graph (torch.jit's oneDNN fusion).

A packed convolution (``packed_conv``) still pays ideep's setup on every call (it describes the convolution to
oneDNN anew before the primitive cache answers): on the project's AVX2 VM, one thread, the aligner's two took
331 µs a 64 × 64 frame packed against 113 µs compiled here, of which oneDNN's own work is ≈ 80 µs
(``ONEDNN_VERBOSE``). oneDNN Graph compiles each convolution + ReLU once, for the input's shape and layout, and
then only executes it. It runs the same primitive as ``F.conv2d`` (``ONEDNN_VERBOSE``: ``brg_conv_fwd`` with the same
``acdb`` input, ``Acdb16a`` / ``Acdb32a`` weights and fused ReLU), so the same bits; as for the packed kernels, the
compiled stack is only used where it gives the modules' bits on probe frames, since a kernel that rounds otherwise
would part every recorded episode (docs/leaderboard.md, step 5). An input of another shape or layout than the one
compiled for takes TorchScript's own fallback, the modules' kernels.
"""

from __future__ import annotations

import contextlib
import warnings
from typing import Callable, Iterator, Sequence

import torch
import torch.nn.functional as F

from uc_evt_bench.hievt.agap.packed_conv import conv_relu

PROBES = 4  # random frames on which the compiled stack must give the modules' bits
WARM_UP_CALLS = 3  # TorchScript's profiling executor fuses after its first calls: these run with the fusion on


class _ConvReLUStack(torch.nn.Module):
    def __init__(self, convs: Sequence[torch.nn.Conv2d]):
        super().__init__()
        self.convs = torch.nn.ModuleList(convs)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for conv in self.convs:
            x = F.relu(conv(x))
        return x


@contextlib.contextmanager
def onednn_fusion(enabled: bool) -> Iterator[None]:
    """TorchScript's process-wide oneDNN Graph switch (``torch.jit.enable_onednn_fusion``) set to ``enabled`` within,
    and put back as it was after; a torch without the switch is left alone."""
    if not hasattr(torch.jit, "onednn_fusion_enabled"):
        yield
        return
    was_on = torch.jit.onednn_fusion_enabled()
    torch.jit.enable_onednn_fusion(enabled)
    try:
        yield
    finally:
        torch.jit.enable_onednn_fusion(was_on)


def modules_stack(convs: Sequence[torch.nn.Conv2d], x: torch.Tensor) -> torch.Tensor:
    """``relu(conv_n(... relu(conv_1(x))))`` through ``F.conv2d``: the modules' own kernels."""
    for conv in convs:
        x = conv_relu(conv, x)
    return x


def fused_conv_relus(convs: Sequence[torch.nn.Conv2d],
                     like: torch.Tensor) -> Callable[[torch.Tensor], torch.Tensor] | None:
    """``x -> modules_stack(convs, x)`` compiled by oneDNN Graph for inputs of ``like``'s shape and strides; None where
    this torch has no oneDNN or no TorchScript fusion for it, for other than float32 weights, or where the compiled
    stack does not give :func:`modules_stack`'s bits on ``PROBES`` random frames laid out as ``like``. The weights
    are read now (frozen into the graph): a later change to them needs a new one."""
    if not (torch.backends.mkldnn.is_available() and hasattr(torch.jit, "enable_onednn_fusion")
            and hasattr(torch.jit, "onednn_fusion_enabled")):
        return None
    if any(conv.weight.dtype != torch.float32 or isinstance(conv.padding, str) for conv in convs):
        return None
    generator = torch.Generator().manual_seed(0)
    probes = [torch.empty_strided(like.shape, like.stride()).copy_(torch.rand(like.shape, generator=generator))
              for _ in range(PROBES)]
    modes = [conv.training for conv in convs]
    try:
        # the process-wide switch on only while this stack is traced and fused
        with onednn_fusion(True), torch.inference_mode(), warnings.catch_warnings():
            # torch.jit's deprecation and tracer warnings say nothing to an agent's user (the fusion exists only
            # there, and the probes below check what it made), and under -W error they would end the agent
            warnings.simplefilter("ignore")
            # freezing wants eval mode; a training run's evaluation shares these modules, so their mode comes back
            compiled = torch.jit.freeze(torch.jit.trace(_ConvReLUStack(convs).eval(), probes[0], check_trace=False))
            for _ in range(WARM_UP_CALLS):
                compiled(probes[0])
    except (RuntimeError, NotImplementedError, AttributeError):  # a build without TorchScript or its fusion
        return None
    finally:
        for conv, mode in zip(convs, modes):
            conv.train(mode)
    with torch.inference_mode():
        for frame in probes:
            expected, fused = modules_stack(convs, frame), compiled(frame)
            if not (torch.equal(expected, fused) and expected.stride() == fused.stride()):
                return None
    return compiled
