"""The optional llama-cpp backend fails early and clearly when it cannot run."""

import pytest

from uc_evt_bench.hievt.aligner import SemanticSpatialGoalAligner


def test_needs_a_model_path(monkeypatch):
    monkeypatch.delenv("HIEVT_LLAMA_MODEL_PATH", raising=False)
    with pytest.raises(ValueError, match="model_path"):
        SemanticSpatialGoalAligner("llama-cpp", memory_bank=None)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothere.gguf"):
        SemanticSpatialGoalAligner("llama-cpp", memory_bank=None, model_path=str(tmp_path / "nothere.gguf"))


def test_missing_extra_is_named(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "llama_cpp", None)  # as if llama-cpp-python were not installed
    model = tmp_path / "m.gguf"
    model.write_bytes(b"GGUF")
    with pytest.raises(RuntimeError, match="pip install llama-cpp-python"):
        SemanticSpatialGoalAligner("llama-cpp", memory_bank=None, model_path=str(model))


def test_unknown_backend_is_refused():
    with pytest.raises(ValueError, match="unknown backend 'gpt'"):
        SemanticSpatialGoalAligner("gpt", memory_bank=None)
