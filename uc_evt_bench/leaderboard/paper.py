"""The paper's own Tables 1-3 (``envs_assets/paper_tables.json``): a Markdown reference section for the leaderboard,
kept apart from its tables, and the paper's cell for an agent here that re-implements one of its rows."""

from __future__ import annotations

import json
from pathlib import Path

from uc_evt_bench.assets import ASSETS

PAPER_FILE = "paper_tables.json"

# The paper's row for each agent here that re-implements it, by registered name. Table 3's full method is the one
# with GPT-4o as its aligner; `hievt`'s aligner is an offline one (docs/aligner.md).
METHODS = {
    "tab:main": {"bbox-pid": "Bbox-based PID", "ensembled-rl": "Ensembled RL", "vla": "OpenVLA", "vlm": "GPT-4o",
                 "hievt": "Ours (HIEVT)"},
    "tab:speed_comparison": {"bbox-pid": "Bbox-based PID", "ensembled-rl": "Ensembled Policy", "vla": "OpenVLA",
                             "vlm": "GPT-4o", "hievt": "Ours (HIEVT)"},
    "tab:ablation": {"hievt-vector-goal": "w/o spatial goal (Vector)",
                     "hievt-no-reward-regression": "w/o reward regression",
                     "hievt-polar-reward": "w/o IoU-based reward", "hievt": "Ours (GPT-4o)"},
}
TRAINING_SCENE = "UCEVT-FlexibleRoom-v0"  # Tables 2 and 3 are measured there


def load(folder: Path | None = None) -> dict | None:
    """The paper's tables: ``folder``'s own copy where it has one (a board may carry its own), else the package's."""
    own = Path(folder) / PAPER_FILE if folder is not None else None
    path = own if own is not None and own.exists() else ASSETS / PAPER_FILE
    return _checked(json.loads(path.read_text()), path) if path.exists() else None


def _checked(paper: dict, path: Path) -> dict:
    """``paper``, if it has what the build and the run's table read; else a ValueError that says what is missing."""
    def fail(what: str):
        raise ValueError(f"{path}: expected {what} (as in the package's envs_assets/{PAPER_FILE})")

    if not isinstance(paper, dict) or not all(k in paper for k in ("source", "note", "cell_format", "tables")):
        fail('an object with "source", "note", "cell_format" and "tables"')
    for table in paper["tables"]:
        if not all(k in table for k in ("id", "title", "extra_column", "columns", "rows")):
            fail('each table with "id", "title", "extra_column", "columns" and "rows"')
        if any(len(row.get("cells", ())) != len(table["columns"]) or "method" not in row for row in table["rows"]):
            fail(f'each row of {table["id"]!r} with a "method" and one cell per column')
    return paper


def cell(paper: dict, agent: str, env_id: str, label: str) -> str | None:
    """The paper's AR/EL/SR cell for ``agent`` (a registered name) in the runner's condition (``env_id``, ``label``:
    "default", "speed=2.0", "switches=1"), or None where the paper has no such row or column."""
    if label == "default":
        table, column = "tab:main", env_id.removeprefix("UCEVT-").removesuffix("-v0")
    elif env_id != TRAINING_SCENE:
        return None
    elif label.startswith("speed="):
        table, column = "tab:speed_comparison", f"{float(label.split('=', 1)[1]):.1f} m/s"
    elif label.startswith("switches="):
        n = int(label.split("=", 1)[1])
        table, column = "tab:ablation", f"{n} switch" + ("es" if n != 1 else "")
    else:
        return None
    method = METHODS[table].get(agent)
    found = next((t for t in paper["tables"] if t["id"] == table), None)
    if method is None or found is None or column not in found["columns"]:
        return None
    row = next((r for r in found["rows"] if r["method"] == method), None)
    return None if row is None else row["cells"][found["columns"].index(column)]


def markdown(paper: dict) -> str:
    """One table per paper table, under a heading that says where the figures come from."""
    out = ["## Reference: the paper's figures (UnrealCV, not comparable row for row)", "",
           f"> {paper['note']}", "", f"Source: {paper['source']}. Cells: {paper['cell_format']}.", ""]
    for table in paper["tables"]:
        extra = [table["extra_column"]] if table["extra_column"] else []
        head = ["method", *extra, *table["columns"]]
        out += [f"**{table['title']}** (`{table['id']}`)", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for row in table["rows"]:
            out.append("| " + " | ".join([row["method"], *([row["extra"]] if extra else []), *row["cells"]]) + " |")
        out.append("")
    fig = paper.get("goal_switch_figure")
    if fig:
        out += [f"**Goal-switch figure** (`{fig['id']}`): {fig['text']}", ""]
    return "\n".join(out)
