"""Stage 3, retrieval-augmented correction (paper, eq. 3) and its memory bank.

The bank holds instructions with their goals as symbols (``close``,
``more_left``...) that :class:`GoalRange` turns into (rho, theta), so the goal
boxes always come from the camera geometry and follow its calibration.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uc_evt_bench.assets import ASSETS
from uc_evt_bench.geometry import Box, bbox_iou
from uc_evt_bench.hievt.goal import Component, GoalRange, SpatialMeaning

DEFAULT_BANK = ASSETS / "aligner" / "memory_bank.json"


def symbol_meaning(symbols: list[str] | tuple[str, ...], gr: GoalRange = GoalRange()) -> SpatialMeaning:
    """The meaning of a bank entry's goal symbols, e.g. ["closer", "left"]."""
    table = {
        "close": ("rho", Component("absolute", gr.close_cm)),
        "far": ("rho", Component("absolute", gr.far_cm)),
        "closer": ("rho", Component("relative", -gr.step_cm)),
        "further": ("rho", Component("relative", gr.step_cm)),
        "keep_distance": ("rho", Component("keep")),
        "left": ("theta", Component("absolute", -gr.side_deg)),
        "right": ("theta", Component("absolute", gr.side_deg)),
        "center": ("theta", Component("absolute", 0.0)),
        "more_left": ("theta", Component("relative", -gr.step_deg)),
        "more_right": ("theta", Component("relative", gr.step_deg)),
        "keep_direction": ("theta", Component("keep")),
    }
    parts: dict[str, Component] = {}
    for sym in symbols:
        if sym not in table:
            raise ValueError(f"unknown goal symbol {sym!r}; known: {sorted(table)}")
        name, comp = table[sym]
        if name in parts:
            raise ValueError(f"goal symbols {symbols!r} set {name} twice")
        parts[name] = comp
    if not parts:
        raise ValueError("a memory entry needs at least one goal symbol")
    return SpatialMeaning(parts.get("rho"), parts.get("theta"))


@dataclass(frozen=True)
class MemoryEntry:
    """One remembered instruction and its goal."""

    text: str
    meaning: SpatialMeaning


class MemoryBank:
    """Instructions with goals, searched by cosine similarity of sentence embeddings."""

    def __init__(self, entries: list[MemoryEntry], encoder):
        if not entries:
            raise ValueError("the memory bank is empty")
        self.entries = entries
        self._encoder = encoder
        self._matrix: np.ndarray | None = None  # bank embeddings, computed on first search

    @classmethod
    def load(cls, path: str | Path, encoder, goal_range: GoalRange = GoalRange()) -> "MemoryBank":
        """Read a bank file: {"entries": [{"text": ..., "goal": [symbols]}]}."""
        data = json.loads(Path(path).read_text())
        entries = [MemoryEntry(e["text"], symbol_meaning(e["goal"], goal_range)) for e in data["entries"]]
        return cls(entries, encoder)

    def nearest(self, text: str) -> tuple[MemoryEntry, float]:
        """The most similar entry and its cosine similarity."""
        if self._matrix is None:
            self._matrix = self._encoder.encode([e.text for e in self.entries])
        sims = self._matrix @ self._encoder.encode([text])[0]
        best = int(np.argmax(sims))
        return self.entries[best], float(sims[best])


def correct(generated: Box, retrieved: Box, iou_threshold: float = 0.5) -> tuple[Box, float, bool]:
    """Paper eq. 3: keep G* when IoU(G*, G_retr) > threshold, else use G_retr. Returns (goal, iou, replaced)."""
    iou = bbox_iou(generated, retrieved)
    if iou > iou_threshold:
        return generated, iou, False
    return retrieved, iou, True
