"""Real FlexibleRoom masks for the tests of policies over them: an episode from seed 3, driven forward and right."""

import gymnasium as gym
import numpy as np


def flexible_room_masks(n: int) -> list[np.ndarray]:
    """The first ``n`` masks of FlexibleRoom's episode from seed 3 under the action [0.3, 0.4] (the target in view)."""
    env = gym.make("UCEVT-FlexibleRoom-v0")
    obs, _ = env.reset(seed=3)
    masks = [obs["mask"]]
    for _ in range(n - 1):
        obs, *_ = env.step(np.array([0.3, 0.4], np.float32))
        masks.append(obs["mask"])
    env.close()
    return masks
