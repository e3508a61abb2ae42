"""No line of the repository's Python is longer than the project's 120 columns, counted in characters as an editor
counts them (a "±" or "→" is one column, though two or three bytes)."""

import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MAX_COLUMNS = 120


def long_lines(text: str) -> list[int]:
    """The 1-based numbers of ``text``'s lines longer than ``MAX_COLUMNS`` characters."""
    return [n for n, line in enumerate(text.splitlines(), 1) if len(line) > MAX_COLUMNS]


def test_columns_are_characters_not_bytes():
    text = "\n".join(["x" * 120, "±" * 120, "→" * 121, "", "y" * 121])  # 240, 360 and 363 bytes on lines 1-3
    assert long_lines(text) == [3, 5]


def test_no_python_line_is_longer_than_120_columns():
    files = subprocess.run(["git", "ls-files", "*.py"], cwd=REPO, capture_output=True, text=True,
                           check=True).stdout.split()
    assert len(files) > 100  # the whole package, its tests, scripts and baselines
    offending = [f"{name}:{n}" for name in files for n in long_lines((REPO / name).read_text(encoding="utf-8"))]
    assert not offending, f"lines over {MAX_COLUMNS} characters: {offending}"
