"""The random baseline: uniform actions from a generator seeded by the episode's seed."""

from __future__ import annotations

import numpy as np


class RandomAgent:
    """Uniform random [linear, angular] in [-1, 1]; reproducible per episode seed."""

    def __init__(self):
        self.rng = np.random.default_rng()

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)

    def act(self, observation) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, size=2).astype(np.float32)
