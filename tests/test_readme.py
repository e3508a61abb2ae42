"""The README's quick-start example runs as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_quick_start_runs(capsys):
    text = README.read_text()
    section = text[text.index("## Quick start"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    exec(compile(code, "README.md quick start", "exec"), {})
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].endswith("(64, 64, 3)")
    assert printed[1].split()[0] in ("lost", "collision", "max_steps")
    assert printed[2].startswith("(2, 64, 64, 3) ('") and printed[2].count("', '") == 1  # two envs' texts
