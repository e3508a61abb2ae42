"""The results table printed at the end of a run: AR/EL/SR per scene and condition, like the paper's."""

from __future__ import annotations

from uc_evt_bench.leaderboard import paper


def _cell(agg: dict, name: str, digits: int) -> str:
    lo, hi = agg[f"{name}_ci"]
    return f"{agg[name]:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def _as_the_paper_prints(agg: dict) -> str:
    """AR/EL/SR in one cell, as the paper's tables print them."""
    return f"{agg['AR']:.0f}/{agg['EL']:.0f}/{agg['SR']:.2f}"


def format_table(doc: dict, paper_tables: dict | None = None) -> str:
    """A plain-text table of the document's aggregates, with 95 % bootstrap intervals in brackets, each cell also as
    AR/EL/SR the way the paper prints them, and beside it the paper's own cell where ``paper_tables``
    (``uc_evt_bench.leaderboard.paper.load()``) has a row for this agent."""
    agent = doc["agent"]
    title = (f"{agent['spec']} ({agent['name']})"
             + ("  [privileged: reported, not ranked]" if agent["privileged"] else ""))
    aggs = list(doc["aggregates"].values())
    theirs = [None if paper_tables is None else paper.cell(paper_tables, agent["spec"], agg["env_id"], agg["condition"])
              for agg in aggs]
    shown = any(c is not None for c in theirs)
    head = ("scene", "condition", "n", "AR", "EL", "SR", "AR/EL/SR") + (("paper (UnrealCV)",) if shown else ())
    rows = []
    for agg, their in zip(aggs, theirs):
        rows.append((agg["env_id"], agg["condition"], str(agg["n"]), _cell(agg, "AR", 1), _cell(agg, "EL", 1),
                     _cell(agg, "SR", 2), _as_the_paper_prints(agg))
                    + ((their or "–",) if shown else ()))
    widths = [max(len(r[k]) for r in (head, *rows)) for k in range(len(head))]
    line = lambda r: "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip()  # noqa: E731
    done = "" if doc["complete"] else f"  (incomplete: {len(doc['episodes'])}/{doc['n_expected']} episodes)"
    out = [title + done, line(head), line(tuple("-" * w for w in widths)), *map(line, rows)]
    if shown:
        out.append("paper (UnrealCV): the paper's own figure for this method, in its own scenes; a reference, not "
                   "comparable cell for cell.")
    return "\n".join(out)


def markdown_table(docs: list[dict]) -> str:
    """One row per results file, one column per aggregate key, cells AR/EL/SR as in the paper's tables."""
    keys = list(dict.fromkeys(k for doc in docs for k in doc["aggregates"]))
    short = [k.replace("UCEVT-", "").replace("-v0", "") for k in keys]
    lines = ["| agent | " + " | ".join(short) + " |", "|---" * (len(keys) + 1) + "|"]
    for doc in docs:
        name = doc["agent"]["spec"] + (" (privileged)" if doc["agent"]["privileged"] else "")
        cells = [_as_the_paper_prints(doc["aggregates"][k]) if k in doc["aggregates"] else "" for k in keys]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m uc_evt_bench.runner.table FILE...``: results files as one Markdown table."""
    import argparse

    from uc_evt_bench.refusals import Refused, report_refused
    from uc_evt_bench.runner.results import read_results

    p = argparse.ArgumentParser(prog="python -m uc_evt_bench.runner.table",
                                description="results files of python -m uc_evt_bench.run as one Markdown table")
    p.add_argument("files", nargs="+", help="results files (.json or .json.gz)")
    try:
        docs = [read_results(path, needs=("agent", "aggregates")) for path in p.parse_args(argv).files]
    except Refused as e:
        return report_refused(e)
    print(markdown_table(docs))
    return 0


if __name__ == "__main__":  # python -m uc_evt_bench.runner.table leaderboard/*/main.json.gz
    raise SystemExit(main())
