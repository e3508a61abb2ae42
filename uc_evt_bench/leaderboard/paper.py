"""The paper's own Tables 1-3 (``leaderboard/paper_tables.json``) as a Markdown reference section, kept apart."""

from __future__ import annotations

import json
from pathlib import Path

PAPER_FILE = "paper_tables.json"


def load(folder: Path) -> dict | None:
    path = Path(folder) / PAPER_FILE
    return json.loads(path.read_text()) if path.exists() else None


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
