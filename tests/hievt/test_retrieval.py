"""Stage 3: eq. 3 with hand-worked boxes, and the memory bank with the real embedding model."""

import json

import numpy as np
import pytest

from uc_evt_bench.geometry import polar_to_bbox
from uc_evt_bench.hievt.aligner import AlignerConfig, SemanticSpatialGoalAligner
from uc_evt_bench.hievt.memory import DEFAULT_BANK, MemoryBank, MemoryEntry, correct, symbol_meaning
from uc_evt_bench.task.instructions import TABLE4_PATH

TALL = (0.5, 0.5, 0.2, 0.4)


def test_iou_at_or_below_half_uses_the_retrieved_goal():
    # inside TALL, 0.2 x 0.2: intersection 0.04, union 0.08 -> IoU exactly 0.5
    retrieved = (0.5, 0.5, 0.2, 0.2)
    assert correct(TALL, retrieved) == (retrieved, pytest.approx(0.5), True)


def test_iou_above_half_keeps_the_generated_goal():
    # 0.2 x 0.3 inside TALL: intersection 0.06, union 0.08 -> IoU 0.75
    assert correct(TALL, (0.5, 0.5, 0.2, 0.3)) == (TALL, pytest.approx(0.75), False)


def test_encoder_matches_sentence_transformers(encoder):
    st = pytest.importorskip("sentence_transformers")
    reference = st.SentenceTransformer(str(encoder.model_dir), device="cpu")
    texts = ["Keep the person on the left.", "Move further away."]
    ours = encoder.encode(texts)
    theirs = reference.encode(texts, normalize_embeddings=True)
    assert np.einsum("ij,ij->i", ours, theirs) == pytest.approx([1.0, 1.0], abs=1e-4)


def test_near_duplicate_corrects_a_goal_that_disagrees(encoder):
    # The parser has no reading of "tail him like a shadow"; a near-duplicate in the bank decides.
    bank = MemoryBank([MemoryEntry("Tail him like a shadow.", symbol_meaning(["close", "center"]))], encoder)
    aligner = SemanticSpatialGoalAligner(memory_bank=bank)
    goal = aligner.align("Tail him like his shadow", None)
    assert goal.accepted and goal.source == "retrieval" and goal.bbox == pytest.approx(polar_to_bbox(200.0, 0.0))
    assert "no directive parsed" in goal.reason


def test_retrieval_replaces_only_when_iou_is_low(encoder):
    close_left = symbol_meaning(["close", "left"])
    bank = MemoryBank([MemoryEntry("Keep the person on the left.", close_left)], encoder)
    # Similarity 1 with the entry; the parser says (350, -20), the entry (200, -20).
    # Same bearing, so the far box nests inside the near one and IoU is the
    # area ratio (200/350)^2 = 0.327 <= 0.5 -> replaced.
    replaced = SemanticSpatialGoalAligner(memory_bank=bank).align("Keep the person on the left.", None)
    assert replaced.source == "retrieval" and replaced.bbox == pytest.approx(polar_to_bbox(200.0, -20.0))
    # With "close" at 330 cm: IoU (330/350)^2 = 0.889 > 0.5 -> the parser's goal is kept.
    cfg = AlignerConfig(goal_range=AlignerConfig().goal_range.__class__(close_cm=330.0))
    kept = SemanticSpatialGoalAligner(config=cfg, memory_bank=MemoryBank(
        [MemoryEntry("Keep the person on the left.", symbol_meaning(["close", "left"], cfg.goal_range))], encoder,
    )).align("Keep the person on the left.", None)
    assert kept.source == "parser" and kept.bbox == pytest.approx(polar_to_bbox(350.0, -20.0))


def test_default_bank_holds_no_table4_instruction():
    bank = json.loads(DEFAULT_BANK.read_text())["entries"]
    table4 = json.loads(TABLE4_PATH.read_text())["instructions"]
    norm = lambda s: s.lower().strip(" .")  # noqa: E731
    assert not {norm(e["text"]) for e in bank} & {norm(i["text"]) for i in table4}
    for e in bank:
        symbol_meaning(e["goal"])  # every entry is well formed
