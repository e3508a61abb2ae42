"""The leaderboard's numbers: per-condition and pooled AR/EL/SR recomputed from records, ranks, Markdown and CSV.

Pure functions over loaded submissions (:class:`uc_evt_bench.leaderboard.verify.Submission`);
the aggregates are recomputed with ``uc_evt_bench.runner.metrics.summarise``,
never copied from the files. Ranking: full runs of non-privileged agents,
by SR then AR of the pooled ranking episodes (main: the unseen scenes;
speed and switches: every condition), best first; equal keys share a rank.
"""

from __future__ import annotations

import csv
import io
import statistics
from dataclasses import dataclass

from uc_evt_bench import registry
from uc_evt_bench.leaderboard.verify import Submission, deviations
from uc_evt_bench.runner.metrics import condition_key, summarise
from uc_evt_bench.runner.protocols import PROTOCOLS

POOLED = {"main": "unseen (pooled)", "speed": "all speeds (pooled)", "switches": "all switch counts (pooled)"}
METRIC_DIGITS = {"AR": 0, "EL": 0, "SR": 2}


@dataclass(frozen=True)
class Entry:
    """One submission's results on one protocol, recomputed from its records."""

    submission: str  # the folder name under leaderboard/
    name: str
    privileged: bool
    deviations: tuple[str, ...]  # how the run differs from the full protocol (empty: full)
    cells: dict  # aggregate key -> summarise() of its records
    pooled: dict | None  # summarise() of the ranking episodes
    ms_per_step: float | None  # median of the records' act_ms_p50 (the submitter's machine)

    @property
    def ranked(self) -> bool:
        return not self.privileged and not self.deviations

    @property
    def why_unranked(self) -> str:
        return "; ".join((["privileged (reads ground truth)"] if self.privileged else []) +
                         (["partial: " + "; ".join(self.deviations)] if self.deviations else []))


def ranking_keys(protocol: str, keys: list[str]) -> list[str]:
    """The aggregate keys pooled for ranking: main uses the unseen scenes only."""
    if protocol == "main":
        unseen = set(registry.env_ids("unseen"))
        return [k for k in keys if k in unseen]
    return list(keys)


def entry(sub: Submission, protocol: str) -> Entry:
    doc = sub.docs[protocol]
    groups: dict[str, list] = {}
    for r in doc["episodes"]:
        groups.setdefault(condition_key(r), []).append(r)
    pooled_records = [r for k in ranking_keys(protocol, list(groups)) for r in groups[k]]
    ms = [r["timing"]["act_ms_p50"] for r in doc["episodes"] if isinstance(r.get("timing"), dict)
          and isinstance(r["timing"].get("act_ms_p50"), (int, float))]
    return Entry(sub.name, sub.meta["name"], sub.meta["privileged"], tuple(deviations(doc["run"])),
                 {k: summarise(v) for k, v in groups.items()}, summarise(pooled_records) if pooled_records else None,
                 statistics.median(ms) if ms else None)


def entries(subs: list[Submission], protocol: str) -> list[Entry]:
    return [entry(s, protocol) for s in subs if protocol in s.docs]


def ranked(rows: list[Entry]) -> list[tuple[int | None, Entry]]:
    """Ranked entries first (by pooled SR, then AR, best first; ties share a rank), then the unranked ones."""
    def key(e: Entry):
        return (-e.pooled["SR"], -e.pooled["AR"]) if e.pooled else (1.0, 0.0)

    order = sorted((e for e in rows if e.ranked), key=lambda e: (key(e), e.submission))
    out, previous = [], None
    for position, e in enumerate(order, start=1):
        rank = out[-1][0] if previous is not None and key(e) == previous else position
        out.append((rank, e))
        previous = key(e)
    return out + [(None, e) for e in sorted((e for e in rows if not e.ranked), key=lambda e: (key(e), e.submission))]


def columns(protocol: str, rows: list[Entry]) -> list[str]:
    """The aggregate keys in the protocol's order: main lists the training scene first, then the unseen ones."""
    present = {k for e in rows for k in e.cells}
    proto = PROTOCOLS[protocol]
    order = [c.key for env in proto.default_scenes() for c in proto.conditions(env)]
    return [k for k in order if k in present] + sorted(present - set(order))


def short(key: str) -> str:
    """Column titles: ``UCEVT-Suburb-v0`` -> ``Suburb``, ``...[speed=2.0]`` -> ``2.0 m/s``,
    ``...[switches=1]`` -> ``1 switch``."""
    if "[" not in key:
        return key.replace("UCEVT-", "").rsplit("-v", 1)[0]
    name, _, value = key[key.index("[") + 1:-1].partition("=")
    units = {"speed": " m/s", "switches": " switch" if value == "1" else " switches"}
    return value + units[name] if name in units else f"{name}={value}"


def fmt(value: float, digits: int) -> str:
    text = f"{value:.{digits}f}"
    return "0" + text[2:] if text.startswith("-0") and float(text) == 0 else text  # no "-0"


def interval(agg: dict, name: str) -> str:
    lo, hi = agg[f"{name}_ci"]
    d = METRIC_DIGITS[name]
    return f"[{fmt(lo, d)}, {fmt(hi, d)}]"


def paper_cell(agg: dict | None) -> str:
    """``AR/EL/SR`` as in the paper, with the SR and AR intervals underneath."""
    if agg is None:
        return "–"
    main = "/".join(fmt(agg[m], METRIC_DIGITS[m]) for m in ("AR", "EL", "SR"))
    return f"{main}<br><sub>SR {interval(agg, 'SR')} AR {interval(agg, 'AR')}</sub>"


def agent_link(e: Entry) -> str:
    return f"[{e.name}]({e.submission}/)"


def markdown(protocol: str, rows: list[Entry]) -> str:
    """The ranked table, then the unranked one (privileged or partial), of one protocol."""
    keys = columns(protocol, rows)
    head = ["#", "agent", *[short(k) for k in keys], POOLED[protocol], "n / cell", "ms/step"]
    table = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    unranked = ["| agent | why not ranked | " + " | ".join([*(short(k) for k in keys), POOLED[protocol]]) + " |",
                "|" + "---|" * (len(keys) + 3)]
    for rank, e in ranked(rows):
        cells = [paper_cell(e.cells.get(k)) for k in keys] + [paper_cell(e.pooled)]
        if rank is None:
            unranked.append(f"| {agent_link(e)} | {e.why_unranked} | " + " | ".join(cells) + " |")
            continue
        n = sorted({agg["n"] for agg in e.cells.values()})
        ms = "–" if e.ms_per_step is None else f"{e.ms_per_step:.2f}"
        table.append(f"| {rank} | {agent_link(e)} | " + " | ".join(cells) + f" | {'/'.join(map(str, n))} | {ms} |")
    if len(table) == 2:
        table.append("| – | *no full run of a non-privileged agent yet* |" + " |" * (len(head) - 2))
    out = table + ([""] + ["Not ranked:", ""] + unranked if len(unranked) > 2 else [])
    return "\n".join(out)


CSV_FIELDS = ["protocol", "rank", "ranked", "submission", "agent", "privileged", "partial", "key", "env_id",
              "condition", "n", "AR", "AR_lo", "AR_hi", "EL", "EL_lo", "EL_hi", "SR", "SR_lo", "SR_hi"]


def csv_text(by_protocol: dict[str, list[Entry]]) -> str:
    """Every cell and pooled figure of every protocol, one row each, full precision (rounded to 1e-9)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(CSV_FIELDS)
    for protocol, rows in by_protocol.items():
        for rank, e in ranked(rows):
            cells = ([(k, e.cells[k]) for k in columns(protocol, [e])]
                     + ([(POOLED[protocol], e.pooled)] if e.pooled else []))
            for key, agg in cells:
                env_id, _, cond = key.partition("[")
                nums = [repr(round(v, 9)) for m in ("AR", "EL", "SR") for v in (agg[m], *agg[f"{m}_ci"])]
                writer.writerow([protocol, "" if rank is None else rank, e.ranked, e.submission, e.name, e.privileged,
                                 bool(e.deviations), key, env_id if key != POOLED[protocol] else "",
                                 cond.rstrip("]") or ("default" if key != POOLED[protocol] else ""), agg["n"], *nums])
    return buf.getvalue()
