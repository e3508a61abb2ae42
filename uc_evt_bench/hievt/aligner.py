"""The Semantic-Spatial Goal Aligner (paper, section 3.1): instruction + current box -> AlignedGoal.

Stages: (1) semantic parsing of the target, (2) spatial-goal generation
G* = G + dG by a backend, (3) retrieval-augmented correction (eq. 3).
``align`` never raises: bad input, a failing backend or a malformed answer
give ``accepted=False`` with the current box kept and the reason stated.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from uc_evt_bench.geometry import Box, bbox_to_polar
from uc_evt_bench.hievt.goal import ZERO_DELTA, AlignedGoal, GoalRange, box_delta, goal_from_meaning, neutral_box
from uc_evt_bench.hievt.llm import BackendError, LlamaCppBackend, OpenAIChatBackend, goal_from_reply
from uc_evt_bench.hievt.memory import DEFAULT_BANK, MemoryBank, correct
from uc_evt_bench.hievt.semantics import parse_target
from uc_evt_bench.hievt.spatial import parse_spatial

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class AlignerConfig:
    """Settings of the aligner; defaults follow the paper where it gives a number."""

    goal_range: GoalRange = field(default_factory=GoalRange)  # goal space and Table 4 step sizes
    iou_threshold: float = 0.5  # eq. 3: G_retr replaces G* when IoU <= this
    # A neighbour at least this similar (cosine) may correct G*; None: the
    # backend's own (0.97 for the embedded parser, 0.85 for language models).
    # MiniLM puts antonyms close ("keep ... left" vs "... right": 0.95), and a
    # neighbour at 0.94 was measured to disagree with a correct parse, so the
    # parser, whose boxes are physical by construction, yields only to
    # near-duplicates; a language model's free-form box is corrected sooner.
    correct_min_similarity: float | None = None
    fallback_min_similarity: float = 0.85  # when the backend finds no directive, a neighbour this similar decides
    max_chars: int = 500  # longer instructions are refused, not truncated [characters]
    default_category: str = "person"  # the benchmark's target when the instruction names none


@dataclass(frozen=True)
class Proposal:
    """A backend's answer before correction; bbox None: no spatial directive found."""

    category: str | None
    attributes: tuple[str, ...]
    bbox: Box | None
    delta: Box


class EmbeddedBackend:
    """Offline backend: the rule-based spatial parser plus the deterministic reasoner."""

    name = "embedded"
    source = "parser"
    correct_min_similarity = 0.97

    def __init__(self, goal_range: GoalRange = GoalRange()):
        self.goal_range = goal_range

    def propose(self, instruction: str, current_bbox: Box | None) -> Proposal:
        target = parse_target(instruction)
        meaning = parse_spatial(instruction, self.goal_range)
        if meaning.empty:
            return Proposal(target.category, target.attributes, None, ZERO_DELTA)
        goal, delta = goal_from_meaning(meaning, current_bbox, self.goal_range)
        return Proposal(target.category, target.attributes, goal, delta)


class _ChatBackend:
    """Wraps a chat model (``complete``) into a backend: prompt, answer parsing, G* = G + dG."""

    source = "llm"
    correct_min_similarity = 0.85

    def __init__(self, chat, goal_range: GoalRange):
        self.chat, self.goal_range, self.name = chat, goal_range, chat.name

    def propose(self, instruction: str, current_bbox: Box | None) -> Proposal:
        base = current_bbox if current_bbox is not None else neutral_box(self.goal_range)
        category, attributes, goal, delta = goal_from_reply(self.chat.complete(instruction, base), base)
        if not attributes:
            attributes = parse_target(instruction).attributes
        return Proposal(category, attributes, goal, delta)


_BACKENDS = {
    "embedded": lambda gr, kw: EmbeddedBackend(gr, **kw),
    "openai": lambda gr, kw: _ChatBackend(OpenAIChatBackend(**kw), gr),
    "llama-cpp": lambda gr, kw: _ChatBackend(LlamaCppBackend(**kw), gr),
}


def check_instruction(instruction, max_chars: int) -> str:
    """Why ``instruction`` cannot be read, or "" when it can."""
    if not isinstance(instruction, str):
        return f"instruction must be text, got {type(instruction).__name__}"
    text = instruction.strip()
    if not text:
        return "empty instruction"
    if len(text) > max_chars:
        return f"instruction is {len(text)} characters long; at most {max_chars} are read"
    letters = [c for c in text if c.isalpha()]
    if not letters:
        return "instruction has no words"
    if sum(c.isascii() for c in letters) < 0.5 * len(letters):
        return "instruction is not in English (mostly non-Latin script)"
    return ""


def _check_box(bbox) -> tuple[Box | None, str]:
    if bbox is None:
        return None, ""
    try:
        box = tuple(float(v) for v in bbox)
        if len(box) != 4 or not all(math.isfinite(v) for v in box) or box[2] <= 0 or box[3] <= 0:
            raise ValueError
        bbox_to_polar(box)
    except (TypeError, ValueError):
        return None, f"current box must be four finite numbers (cx, cy, w, h) with w, h > 0, got {bbox!r}"
    return box, ""  # type: ignore[return-value]


class SemanticSpatialGoalAligner:
    """Instruction -> target attributes + goal box, with any backend and eq. 3 correction.

    ``backend``: "embedded" (default, offline), "openai" or "llama-cpp"; extra
    keyword arguments go to the backend (base_url, model, api_key, timeout_s;
    model_path). ``memory_bank``: a bank file, a :class:`MemoryBank`, or None
    to turn retrieval off. ``encoder``: the sentence encoder for the bank
    (default: all-MiniLM-L6-v2, loaded on first use).
    """

    def __init__(self, backend: str = "embedded", *, config: AlignerConfig = AlignerConfig(),
                 memory_bank: str | Path | MemoryBank | None = DEFAULT_BANK, encoder=None, **backend_kwargs):
        if backend not in _BACKENDS:
            raise ValueError(f"unknown backend {backend!r}; choose one of {sorted(_BACKENDS)}")
        self.config = config
        self.backend = _BACKENDS[backend](config.goal_range, backend_kwargs)
        own = config.correct_min_similarity
        self._correct_min_similarity = own if own is not None else self.backend.correct_min_similarity
        if memory_bank is None or isinstance(memory_bank, MemoryBank):
            self.memory = memory_bank
        else:
            if encoder is None:
                from uc_evt_bench.hievt.encoder import get_encoder

                encoder = get_encoder()
            self.memory = MemoryBank.load(memory_bank, encoder, config.goal_range)

    def align(self, instruction: str, current_bbox: Box | None = None) -> AlignedGoal:
        """The goal for ``instruction`` given the target's current box (None: not seen)."""
        start = time.perf_counter()
        box, why = _check_box(current_bbox)
        why = why or check_instruction(instruction, self.config.max_chars)
        if why:
            return self._rejected(start, box, why)
        try:
            proposal = self.backend.propose(instruction, box)
        except Exception as exc:  # a backend bug must not reach the control loop, but must not pass unseen either:
            # the agent keeps its goal on a rejection and says nothing, so a dead server would look like a bad policy
            why = (f"{self.backend.name} backend: {exc}" if isinstance(exc, BackendError) else
                   f"{self.backend.name} backend failed: {type(exc).__name__}: {exc}")
            _log.warning("instruction %r kept the current goal: %s", instruction, why)
            return self._rejected(start, box, why)
        category = proposal.category or self.config.default_category
        target = (category, proposal.attributes)
        notes: list[str] = []
        goal, source, reason = proposal.bbox, self.backend.source, ""
        if self.memory is not None:
            try:
                entry, sim = self.memory.nearest(instruction)
            except Exception as exc:
                entry, sim = None, 0.0
                notes.append(f"retrieval failed: {type(exc).__name__}: {exc}")
            if entry is not None:
                retrieved, _ = goal_from_meaning(entry.meaning, box, self.config.goal_range)
                notes.append(f"nearest memory {entry.text!r} (cos {sim:.2f})")
                if goal is None and sim >= self.config.fallback_min_similarity:
                    goal, source = retrieved, "retrieval"
                    reason = f"no directive parsed; memory entry {entry.text!r} (cos {sim:.2f}) used"
                elif goal is not None and sim >= self._correct_min_similarity:
                    goal, iou, replaced = correct(goal, retrieved, self.config.iou_threshold)
                    if replaced:
                        source = "retrieval"
                        reason = (f"IoU {iou:.2f} <= {self.config.iou_threshold} with memory entry "
                                  f"{entry.text!r}: corrected")
        if goal is None:
            why = "no spatial directive understood (distance or direction); current goal kept"
            return self._rejected(start, box, why, target, tuple(notes))
        base = box if box is not None else neutral_box(self.config.goal_range)
        return AlignedGoal(category, target[1], goal, box_delta(goal, base), source,
                           time.perf_counter() - start, reason, True, tuple(notes))

    def _rejected(self, start, box, reason, target=None, notes=()) -> AlignedGoal:
        category, attributes = target if target else (self.config.default_category, ())
        return AlignedGoal(category, attributes, box, ZERO_DELTA, "rejected", time.perf_counter() - start,
                           reason, False, notes)
