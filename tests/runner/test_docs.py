"""The agent printed in docs/runner.md runs through the benchmark by path, as the text says."""

import re

from cli_support import REPO
from uc_evt_bench.runner.evaluate import RunConfig, evaluate


def test_the_documented_agent_runs_by_path(tmp_path):
    text = (REPO / "docs" / "runner.md").read_text()
    code = re.search(r"```python\n(# my_tracker.py\n.*?)```", text, re.S).group(1)
    assert len(code.strip().splitlines()) <= 20  # "a class of about 15 lines"
    path = tmp_path / "my_tracker.py"
    path.write_text(code)
    doc = evaluate(RunConfig(agent=f"{path}:Follow", scenes="FlexibleRoom", episodes=2,
                             env_kwargs=(("max_steps", 30),), out=tmp_path / "r.json", workers=1, progress=False))
    assert doc["complete"] and doc["agent"]["name"] == "Follow" and len(doc["episodes"]) == 2
