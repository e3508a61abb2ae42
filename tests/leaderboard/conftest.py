"""Tiny real submissions, made once per session by the runner in this process (2 episodes of 30 steps a condition)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from board_support import make_submission


@pytest.fixture(scope="session")
def board(tmp_path_factory) -> Path:
    """A leaderboard folder with three tiny partial submissions: bbox-pid (with traces), random, state-pid."""
    root = tmp_path_factory.mktemp("board") / "leaderboard"
    make_submission(root / "bbox-pid", "bbox-pid", traces=True)
    make_submission(root / "random", "random", protocols=("main",))
    make_submission(root / "state-pid", "state-pid", protocols=("speed",))
    return root


@pytest.fixture
def copy_of(tmp_path):
    """A fresh copy of a submission folder, to tamper with."""
    def _copy(src: Path) -> Path:
        dst = tmp_path / src.name
        shutil.copytree(src, dst)
        return dst
    return _copy
