"""Fixtures of the runner tests (helpers: cli_support.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from cli_support import AGENT_FILE


@pytest.fixture
def agent_file(tmp_path: Path) -> Path:
    path = tmp_path / "my_agent.py"
    path.write_text(AGENT_FILE)
    return path
