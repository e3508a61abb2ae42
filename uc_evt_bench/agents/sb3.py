"""Stable-Baselines3 models as benchmark agents: any object with SB3's ``predict``, or a saved model zip."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from uc_evt_bench.agents.observation import InstructionEncoder
from uc_evt_bench.task.instructions import Instruction


def _encoder_mode(predictor: Any) -> str:
    """Which ``GoalObservation`` mode the model was trained with, from its observation space's keys."""
    keys = set(getattr(getattr(predictor, "observation_space", None), "spaces", {}) or {})
    if "tokens" in keys:
        return "tokens"
    return "goal"


class SB3Agent:
    """Adapts a predictor (``predict(obs, state, episode_start, deterministic)``) to the agent protocol.

    The env's observation goes through the same ``InstructionEncoder`` that
    ``GoalObservation`` used in training, so a model trained on the wrapped env
    acts on the raw one. Recurrent state is kept across steps and cleared on ``reset``.
    """

    def __init__(self, predictor: Any, mode: str | None = None, instructions: Sequence[Instruction] | None = None,
                 deterministic: bool = True):
        if not callable(getattr(predictor, "predict", None)):
            raise TypeError(f"{predictor!r} has no predict(observation, state, episode_start, deterministic) method")
        self.predictor, self.deterministic = predictor, deterministic
        self.encoder = InstructionEncoder(mode or _encoder_mode(predictor), instructions)
        self.name = type(predictor).__name__
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self.encoder.reset()
        self.state, self.episode_start = None, np.array([True])

    def act(self, observation: dict) -> np.ndarray:
        action, self.state = self.predictor.predict(self.encoder.encode(observation), state=self.state,
                                                    episode_start=self.episode_start, deterministic=self.deterministic)
        self.episode_start = np.array([False])
        return np.asarray(action, dtype=np.float32).reshape(2)


def load_sb3_policy(path: str | Path):
    """The policy saved in an SB3 model zip, whatever algorithm trained it (PPO, A2C, SAC, TD3, ...).

    Inference needs only the policy, so this rebuilds it from the zip's stored
    class, spaces and weights instead of asking the user which algorithm made it.
    """
    try:
        from stable_baselines3.common.save_util import load_from_zip_file
    except ImportError as e:
        raise ImportError("loading an SB3 model zip needs stable-baselines3: pip install 'uc-evt-bench[sb3]'") from e
    data, params, _ = load_from_zip_file(str(path), device="cpu")
    if not data or "policy_class" not in data or not params or "policy" not in params:
        raise ValueError(f"{path} is not a Stable-Baselines3 model zip (no policy class or weights inside)")
    kwargs = dict(data.get("policy_kwargs") or {})
    if data.get("use_sde"):
        kwargs["use_sde"] = True
    policy = data["policy_class"](data["observation_space"], data["action_space"], lambda _progress: 0.0, **kwargs)
    policy.load_state_dict(params["policy"])
    policy.set_training_mode(False)
    return policy
