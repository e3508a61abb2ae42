"""How a policy file stores its weights: float32, float16, or int8 with one scale per output row.

Every shipped weights file stays in the repository's history, under the 50 MB cap, so the storage is chosen
by size. int8 keeps each weight matrix (or conv kernel) ``w`` as ``q = round(w / s)`` in [-127, 127] with
``s = max |w[row]| / 127`` for each output row (a row of zeros gets ``s = 1``), next to it under
``"<name>.int8_scale"``; vectors (biases) stay float32, being few. ``widened_state`` gives ``q * s`` in
float32, the same numbers on every load and every CPU (one IEEE product an element), off ``w`` by at most
``s / 2``.
"""

from __future__ import annotations

import torch

STORAGES = ("float32", "float16", "int8")
SCALE_SUFFIX = ".int8_scale"
INT8_LEVELS = 127


def int8_rows(weight: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """``(q, s)``: ``weight`` (2-D or more, rows along dim 0) as int8 and its float32 scale per row."""
    w = weight.detach().float()
    scale = w.abs().amax(dim=tuple(range(1, w.ndim)), keepdim=True) / INT8_LEVELS
    scale = torch.where(scale > 0, scale, torch.ones_like(scale))
    return torch.round(w / scale).clamp(-INT8_LEVELS, INT8_LEVELS).to(torch.int8), scale


def stored_state(state: dict[str, torch.Tensor], storage: str) -> dict[str, torch.Tensor]:
    """A module's state dict as a file stores it: ``storage`` is "float32", "float16" or "int8"."""
    if storage in ("float32", "float16"):
        dtype = getattr(torch, storage)
        return {k: v.to(dtype) if v.is_floating_point() else v for k, v in state.items()}
    if storage != "int8":
        raise ValueError(f"storage must be one of {', '.join(map(repr, STORAGES))}, got {storage!r}")
    out = {}
    for name, value in state.items():
        if value.is_floating_point() and value.ndim >= 2:
            out[name], out[name + SCALE_SUFFIX] = int8_rows(value)
        else:
            out[name] = value.float() if value.is_floating_point() else value
    return out


def widened_state(stored: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """The state dict ``load_state_dict`` takes: int8 entries times their row scales, in float32."""
    out = {}
    for name, value in stored.items():
        if name.endswith(SCALE_SUFFIX):
            continue
        scale = stored.get(name + SCALE_SUFFIX)
        if scale is not None:
            if value.dtype != torch.int8:
                raise ValueError(f"{name} has a row scale but is stored as {value.dtype}, expected torch.int8")
            value = value.float() * scale
        out[name] = value
    return out
