"""``vla``: the paper's OpenVLA baseline (appendix D), a vision-language-action model behind a REST server.

The paper fine-tuned OpenVLA (LoRA) on the teacher's trajectories with its action head cut to two numbers,
linear and angular velocity, each trajectory paired with an instruction of its goal. Here the agent is the
client of OpenVLA's own server (``vla-scripts/deploy.py`` of the openvla repository, or anything speaking
its wire format):

- Each step: ``POST <base_url>/act`` with ``{"image": <the first-person RGB view>, "instruction": <the
  instruction in force>}`` (plus ``"unnorm_key"`` when given), the image encoded as json-numpy does
  (``{"__numpy__": base64 bytes, "dtype": "|u1", "shape": [S, S, 3]}``), which is what that server decodes.
- The answer: an array (json-numpy encoded, or a plain JSON list) whose first two numbers are
  ``[linear, angular]`` in the env's units (−1…1), clipped to them. The paper's OpenVLA ran at 8 FPS:
  ``--latency 0.125`` charges that.
- The server: ``HIEVT_VLA_URL`` (default ``http://127.0.0.1:8000``), ``HIEVT_VLA_TIMEOUT_S`` (default 10),
  or the same as arguments.
- An answer that is not an array of at least two finite numbers, a timeout or an error answer: the tracker
  stops for that step, and ``failures`` counts it. A server that cannot be reached raises.

This is the one baseline that sees the RGB view (``observes_rgb``); the mask is not sent. No model can be
fetched on this machine, so it is tested against a real HTTP server on loopback speaking that format, and
has no leaderboard entry.
"""

from __future__ import annotations

import base64
import json
import os

import numpy as np

from uc_evt_bench.hievt.llm import BackendError, BackendUnreachable, post_json


def encode_array(array: np.ndarray) -> dict:
    """json-numpy's encoding of an array: its raw bytes in base64, its dtype descriptor and shape."""
    array = np.ascontiguousarray(array)
    return {"__numpy__": base64.b64encode(array.tobytes()).decode(), "dtype": array.dtype.str,
            "shape": list(array.shape)}


def action_from_answer(payload: bytes) -> np.ndarray:
    """``[linear, angular]`` from the server's answer, clipped to [-1, 1]; ``BackendError`` if it is not an
    array of at least two finite numbers."""
    try:
        answer = json.loads(payload)
        if isinstance(answer, dict) and "__numpy__" in answer:
            values = np.frombuffer(base64.b64decode(answer["__numpy__"]), np.dtype(answer["dtype"]))
        else:
            values = np.asarray(answer, dtype=np.float64).ravel()
        action = np.asarray(values[:2], dtype=np.float32)
    except (ValueError, TypeError, KeyError):
        raise BackendError(f"not an action array: {payload[:120]!r}") from None
    if action.shape != (2,) or not np.all(np.isfinite(action)):
        raise BackendError(f"an action is at least two finite numbers [linear, angular], got {payload[:120]!r}")
    return np.clip(action, -1.0, 1.0)


class VLAAgent:
    """RGB view + instruction → OpenVLA-style server → ``[linear, angular]``."""

    privileged = False
    observes_rgb = True

    def __init__(self, base_url: str | None = None, timeout_s: float | None = None, unnorm_key: str | None = None):
        env = os.environ.get
        self.base_url = (base_url or env("HIEVT_VLA_URL") or "http://127.0.0.1:8000").rstrip("/")
        self.timeout_s = float(timeout_s if timeout_s is not None else env("HIEVT_VLA_TIMEOUT_S", "10"))
        if not self.timeout_s > 0:
            raise ValueError(f"timeout_s must be > 0, got {self.timeout_s!r}")
        self.unnorm_key = unnorm_key
        self.failures: list[str] = []

    def reset(self, seed: int | None = None) -> None:
        self.failures = []

    def act(self, observation) -> np.ndarray:
        if "rgb" not in observation:
            raise ValueError("the vla agent needs observation['rgb'] (an env made with rgb=True; the runner "
                             "makes one for an agent with observes_rgb = True)")
        body = {"image": encode_array(observation["rgb"]), "instruction": observation["instruction"]}
        if self.unnorm_key:
            body["unnorm_key"] = self.unnorm_key
        try:
            return action_from_answer(post_json(f"{self.base_url}/act", json.dumps(body).encode(), self.timeout_s,
                                                server=self.base_url))
        except BackendUnreachable:
            raise  # no episode would mean anything
        except BackendError as e:
            self.failures.append(str(e))
            return np.zeros(2, np.float32)
