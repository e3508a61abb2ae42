"""``vlm``: the paper's GPT-4o baseline (appendix D): a chat model picks one of five actions from the target's
box and the goal box, written as text.

The paper gave GPT-4o the two boxes rather than the image, because from the image "the alignment performance
is quite poor", with the system prompt of its appendix figure (``vlm_prompt.txt``, verbatim). Here:

- The goal box: bbox-pid's keyword rules (:func:`baselines.bbox_pid.goal_from_words`), as the box where a
  reference person at that (rho*, theta*) appears. The target box: the mask's white pixels, or "none" when
  the target is out of the mask. Both as ``[cx, cy, w, h]``, fractions of the image.
- The server: any OpenAI-compatible chat-completions endpoint, set as for the goal aligner's ``openai``
  backend: ``HIEVT_OPENAI_BASE_URL``, ``HIEVT_OPENAI_MODEL`` (default gpt-4o), ``HIEVT_OPENAI_API_KEY``,
  ``HIEVT_OPENAI_TIMEOUT_S`` (default 10), or the same as arguments.
- The answer: the last of the prompt's five action names in the reply, as a rate for one step: forward or
  back at full speed, stop, or a turn at full rate while driving at half speed (the prompt's 0.25 m per 15°).
  One request per step; run with ``--latency 2.63`` to charge the paper's 0.38 FPS, so that each answer is
  held for the 26 steps it took (docs/runner.md, real-time mode).
- A reply with no action name, a timeout or an error answer: the tracker stops for that step, and
  ``failures`` counts it. A server that cannot be reached at all raises, since no episode would mean anything.

No model can be fetched on this machine, so the baseline is tested against a real HTTP server on loopback
that answers as a chat model would, and has no leaderboard entry.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from baselines.bbox_pid import InstructionGoal
from uc_evt_bench.geometry import Box, clip_bbox, polar_to_bbox
from uc_evt_bench.hievt.llm import BackendError, BackendUnreachable, OpenAIChatBackend
from uc_evt_bench.world.camera import target_box

SYSTEM_PROMPT = Path(__file__).with_name("vlm_prompt.txt").read_text()
# The prompt's actions as [linear, angular] rates (positive angular turns right).
ACTIONS = {
    "move forward": (1.0, 0.0),
    "move backward": (-1.0, 0.0),
    "stop": (0.0, 0.0),
    "turn left": (0.5, -1.0),
    "turn right": (0.5, 1.0),
}
_ACTION_NAME = re.compile(r"\b(" + "|".join(ACTIONS) + r")\b", re.IGNORECASE)


def box_text(box: Box | None) -> str:
    return "none (the target is not in view)" if box is None else "[" + ", ".join(f"{v:.3f}" for v in box) + "]"


def user_message(goal_box: Box, target: Box | None) -> str:
    return f"Goal bounding box: {box_text(goal_box)}\nTarget bounding box: {box_text(target)}"


def action_from_reply(reply: str) -> str:
    """The last of the five action names in ``reply`` (the prompt asks for the action alone; a model may
    explain first)."""
    names = _ACTION_NAME.findall(reply or "")
    if not names:
        raise BackendError(f"the reply names none of {sorted(ACTIONS)}: {(reply or '')[:120]!r}")
    return names[-1].lower()


class VLMAgent:
    """A chat model choosing the tracker's action from the two boxes, one request per step."""

    privileged = False

    def __init__(self, backend: OpenAIChatBackend | None = None, **backend_kwargs):
        # max_tokens: the answer is a couple of words; a model that reasons first still fits
        self.backend = backend or OpenAIChatBackend(**{"max_tokens": 100, **backend_kwargs})
        self.failures: list[str] = []  # why each step's answer was not used, this episode
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self.goal_in_force = InstructionGoal()
        self.failures = []

    def act(self, observation) -> np.ndarray:
        goal = self.goal_in_force(observation["instruction"])
        goal_box = clip_bbox(polar_to_bbox(goal.rho_cm, goal.theta_deg))
        messages = [{"role": "system", "content": SYSTEM_PROMPT},
                    {"role": "user", "content": user_message(goal_box, target_box(observation["mask"]))}]
        try:
            name = action_from_reply(self.backend.chat(messages))
        except BackendUnreachable:
            raise
        except BackendError as exc:
            self.failures.append(str(exc))
            name = "stop"
        return np.array(ACTIONS[name], dtype=np.float32)
