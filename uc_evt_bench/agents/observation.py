"""An observation wrapper that makes the env trainable by Stable-Baselines3 out of the box.

SB3 cannot take gymnasium's ``Text`` space, so the wrapper replaces the
``"instruction"`` text by numbers and keeps the mask, a (S, S, 3) uint8 image
that SB3's ``MultiInputPolicy`` recognises and feeds to its CNN:

- ``mode="goal"``: ``"goal"``, ``Box(-1, 1, (2,))``, the instruction's spatial
  goal ``[(rho* - 400) / 200, theta* / 25]`` as the instruction table defines
  it (relative instructions are applied to the goal in force). This is an
  oracle parser: it reads the table, so it only knows the table's texts.
- ``mode="tokens"``: ``"tokens"``, ``MultiDiscrete([V] * 16)``, the word ids of
  the text over the table's vocabulary (0 = padding, 1 = unknown word), which
  SB3 one-hot encodes. It takes any text; the policy has to learn the meaning.

    env = GoalObservation(gym.make("UCEVT-FlexibleRoom-v0"))
    stable_baselines3.PPO("MultiInputPolicy", env).learn(10_000)

Limitation: the agent sees text only, so a relative instruction repeated
verbatim at the next switch is not seen as new (the paper's protocol has no
relative switches: ``relative_share=0``).
"""

from __future__ import annotations

import re
from typing import Literal, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from uc_evt_bench.task.goals import Goal
from uc_evt_bench.task.instructions import Instruction, load_instructions

GOAL_CENTRE_RHO_CM, GOAL_HALF_RANGE_RHO_CM = 400.0, 200.0  # rho* in [200, 600] -> [-1, 1]
GOAL_HALF_RANGE_THETA_DEG = 25.0  # theta* in [-25, 25] -> [-1, 1]
NEUTRAL_GOAL = Goal(350.0, 0.0)  # what a relative instruction applies to if none came before
MAX_TOKENS = 16
PAD, UNKNOWN = 0, 1
_WORD = re.compile(r"[a-z]+")


def tokenize(text: str) -> list[str]:
    return _WORD.findall(text.lower())


class InstructionEncoder:
    """Turns the instruction texts of one episode into numbers; ``reset`` between episodes."""

    def __init__(self, mode: Literal["goal", "tokens"] = "goal", instructions: Sequence[Instruction] | None = None,
                 max_tokens: int = MAX_TOKENS):
        if mode not in ("goal", "tokens"):
            raise ValueError(f"mode must be 'goal' or 'tokens', got {mode!r}")
        self.mode, self.max_tokens = mode, max_tokens
        table = tuple(instructions) if instructions is not None else load_instructions()
        self.by_text = {i.text: i for i in table}
        words = sorted({w for i in table for w in tokenize(i.text)})
        self.vocab = {w: k + 2 for k, w in enumerate(words)}
        self.space = (spaces.Box(-1.0, 1.0, (2,), np.float32) if mode == "goal"
                      else spaces.MultiDiscrete([len(self.vocab) + 2] * max_tokens))
        self.reset()

    def reset(self) -> None:
        self.goal: Goal | None = None
        self.last_text: str | None = None

    def __call__(self, text: str) -> np.ndarray:
        return self.goal_vector(text) if self.mode == "goal" else self.token_ids(text)

    def goal_vector(self, text: str) -> np.ndarray:
        if text != self.last_text:  # a relative instruction moves the goal once, when it appears
            if text not in self.by_text:
                raise ValueError(f"instruction {text!r} is not in the instruction table; the 'goal' mode only knows "
                                 "the table's texts, use mode='tokens' for free text")
            self.goal = self.by_text[text].apply(self.goal or NEUTRAL_GOAL)
            self.last_text = text
        g = self.goal
        return np.clip(np.array([(g.rho_cm - GOAL_CENTRE_RHO_CM) / GOAL_HALF_RANGE_RHO_CM,
                                 g.theta_deg / GOAL_HALF_RANGE_THETA_DEG], dtype=np.float32), -1.0, 1.0)

    def token_ids(self, text: str) -> np.ndarray:
        ids = [self.vocab.get(w, UNKNOWN) for w in tokenize(text)][: self.max_tokens]
        return np.array(ids + [PAD] * (self.max_tokens - len(ids)), dtype=np.int64)

    def encode(self, observation: dict) -> dict:
        """The wrapped observation: every key but ``"instruction"``, plus ``"goal"`` or ``"tokens"``."""
        out = {k: v for k, v in observation.items() if k != "instruction"}
        out[self.mode] = self(observation["instruction"])
        return out


class GoalObservation(gym.ObservationWrapper):
    """Replaces the instruction text by a goal vector or token ids (see the module docstring)."""

    def __init__(self, env: gym.Env, mode: Literal["goal", "tokens"] = "goal"):
        super().__init__(env)
        table = getattr(env.unwrapped, "instruction_space", None)
        self.encoder = InstructionEncoder(mode, table.instructions if table is not None else None)
        inner = env.observation_space
        if not isinstance(inner, spaces.Dict) or "instruction" not in inner.spaces:
            raise ValueError(f"GoalObservation wraps a Dict observation with an 'instruction' key, got {inner!r}")
        keys = {k: s for k, s in inner.spaces.items() if k != "instruction"}
        self.observation_space = spaces.Dict({**keys, mode: self.encoder.space})

    def reset(self, **kwargs):
        self.encoder.reset()
        return super().reset(**kwargs)

    def observation(self, observation):
        return self.encoder.encode(observation)
