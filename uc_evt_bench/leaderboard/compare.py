"""``compare``: is one agent better than another on the same episodes? A paired comparison of results files.

Two agents run on the same seeds meet the same episodes, so the fair question is episode by episode: of the
episodes where exactly one of them reached the horizon, how many went each way. Their difference in SR is
(won − lost) / n, and under "no difference" each of those discordant episodes is a fair coin, so:

- the noise of the net count (won − lost) is ±√(won + lost), one standard deviation;
- the exact two-sided sign test (McNemar's exact test) gives the chance of a split at least this uneven.

A trajectory that parts once parts for good, so many episodes swap even between near-equal agents, and a net
figure within its noise says nothing. The paired mean of the return difference (AR) comes with a percentile-
bootstrap interval over the paired episodes (``metrics.bootstrap_ci``).

Files are pooled by the agent they record (``agent.spec``): several files of one agent (the board's seeds and
held-out ones, say) count as one larger set. A file given as ``LABEL=PATH`` is pooled under LABEL instead, so
two runs of one agent (before and after a change of its weights, say) can be set against each other. Episodes
are paired by env, condition, seed, horizon and env arguments; those that only one side played are counted and
left out.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

from uc_evt_bench import registry
from uc_evt_bench.leaderboard.tables import short
from uc_evt_bench.refusals import Refused
from uc_evt_bench.runner.metrics import bootstrap_ci, condition_key, successes
from uc_evt_bench.runner.results import read_results, record_id

ALL = "all"  # the row that pools every cell
UNSEEN = "unseen"  # the row that pools the unseen scenes' cells, when the files hold several and more
UNSEEN_IDS = frozenset(registry.env_ids("unseen"))
SCENE_ORDER = registry.env_ids()


def board_order(record: Mapping) -> tuple:
    """Cells as the board lists them: the training scene, then the unseen ones in registry order; conditions
    (speeds, switch counts) in order within a scene."""
    order = SCENE_ORDER.index(record["env_id"]) if record["env_id"] in SCENE_ORDER else len(SCENE_ORDER)
    return order, condition_key(record)  # the key starts with the env id, so unknown scenes sort by name


class CompareError(Refused):
    """The files cannot be compared as given (and why): bad input, refused with the project's one status for it."""


def episode_key(record: Mapping) -> tuple:
    """What makes two records the same episode: env, condition, seed, horizon and env arguments."""
    return (*record_id(record), int(record["max_steps"]), record.get("env_version"),
            json.dumps(record.get("env_kwargs", {}), sort_keys=True))


def sign_test_p(won: int, lost: int) -> float:
    """Exact two-sided sign test: the chance, with each discordant episode a fair coin, of a split at least as
    uneven as ``won`` against ``lost`` (1.0 with no discordant episode)."""
    n, k = won + lost, min(won, lost)
    if n == 0:
        return 1.0
    return min(1.0, 2.0 * sum(math.comb(n, i) for i in range(k + 1)) / 2.0 ** n)


def labelled(arg: str | Path) -> tuple[Path, str | None]:
    """``LABEL=PATH`` → (PATH, LABEL); a plain path (or one that exists as written) → (path, None)."""
    text = str(arg)
    label, sep, path = text.partition("=")
    if sep and label and path and "/" not in label and not Path(text).exists():
        return Path(path), label
    return Path(text), None


def pooled_episodes(paths: Iterable[str | Path]) -> dict[str, dict[tuple, dict]]:
    """agent spec (or the file's label) → episode key → record, over all the files. A file holds one agent; an
    episode that two files of one agent both hold must agree (one seed, one trajectory), else it is an error."""
    agents: dict[str, dict[tuple, dict]] = {}
    for arg in paths:
        path, label = labelled(arg)
        try:
            doc = read_results(path)
            spec, records = label or doc["agent"]["spec"], doc["episodes"]
        except ValueError as e:
            raise CompareError(str(e)) from None
        except (KeyError, TypeError) as e:  # an agent without its spec
            raise CompareError(f"{path}: not a results file of python -m uc_evt_bench.run ({e})") from None
        mine = agents.setdefault(spec, {})
        for r in records:
            key = episode_key(r)
            seen = mine.get(key)
            if seen is not None and (seen["length"], seen["return"]) != (r["length"], r["return"]):
                raise CompareError(f"{path}: {spec} played {key[:3]} twice with different outcomes "
                                   f"(length {seen['length']} and {r['length']}); files of one agent must come "
                                   "from the same code and MKL branch to be pooled (label two runs apart: LABEL=PATH)")
            mine[key] = r
    return agents


@dataclass(frozen=True)
class PairedRow:
    """One agent against the base over the paired episodes of one cell (or ``ALL``)."""

    cell: str
    n: int
    base_successes: int
    successes: int
    won: int  # reached the horizon where the base did not
    lost: int  # the other way
    ar_difference: float  # mean return, this agent minus the base
    ar_interval: tuple[float, float]

    @property
    def net(self) -> int:
        return self.won - self.lost

    @property
    def noise(self) -> float:
        return math.sqrt(self.won + self.lost)

    @property
    def p_value(self) -> float:
        return sign_test_p(self.won, self.lost)


def paired_row(cell: str, pairs: Sequence[tuple[dict, dict]]) -> PairedRow:
    """``pairs``: (base record, other record) of the same episodes."""
    base = successes([b for b, _ in pairs]).astype(bool)  # SR's test: the episode ran to its horizon
    other = successes([o for _, o in pairs]).astype(bool)
    diff = [float(o["return"]) - float(b["return"]) for b, o in pairs]
    return PairedRow(cell, len(pairs), int(base.sum()), int(other.sum()), int((other & ~base).sum()),
                     int((base & ~other).sum()), float(np.mean(diff)), bootstrap_ci(diff))


@dataclass(frozen=True)
class Comparison:
    """One agent (``other``) against the base, on the episodes both played."""

    base: str
    other: str
    rows: tuple[PairedRow, ...]  # one per cell, then UNSEEN (main) and ALL
    only_base: int  # episodes the base played and the other did not
    only_other: int


def compare(base: Mapping[tuple, dict], other: Mapping[tuple, dict], base_name: str, other_name: str) -> Comparison:
    shared = [k for k in base if k in other]
    if not shared:
        raise CompareError(f"{base_name} and {other_name} share no episode: run both on the same protocol, "
                           "--seed and --episodes")
    cells: dict[str, list] = {}
    for k in shared:
        cells.setdefault(condition_key(base[k]), []).append((base[k], other[k]))
    cells = dict(sorted(cells.items(), key=lambda item: board_order(item[1][0][0])))
    rows = [paired_row(c, pairs) for c, pairs in cells.items()]
    everything = [p for pairs in cells.values() for p in pairs]
    unseen = [p for p in everything if p[0]["env_id"] in UNSEEN_IDS]
    if 1 < len({b["env_id"] for b, _ in unseen}) and len(unseen) < len(shared):  # main: the board's ranking pool
        rows.append(paired_row(UNSEEN, unseen))
    if len(rows) > 1:
        rows.append(paired_row(ALL, everything))
    return Comparison(base_name, other_name, tuple(rows), len(base) - len(shared), len(other) - len(shared))


def compare_files(paths: Sequence[str | Path], base: str | None = None) -> list[Comparison]:
    """Each agent in the files against ``base`` (an agent spec; default: the first file's agent)."""
    agents = pooled_episodes(paths)
    if len(agents) < 2:
        raise CompareError(f"the files hold one agent ({', '.join(agents)}); compare needs two or more")
    base = base if base is not None else next(iter(agents))
    if base not in agents:
        raise CompareError(f"--base {base!r} is none of the files' agents: {', '.join(agents)}")
    return [compare(agents[base], eps, base, name) for name, eps in agents.items() if name != base]


def format_comparison(c: Comparison) -> str:
    head = ("cell", "n", "base SR", "SR", "won", "lost", "net", "noise", "p (sign test)", "ΔAR [95 %]")
    rows = [(r.cell if r.cell in (ALL, UNSEEN) else short(r.cell), str(r.n), f"{r.base_successes / r.n:.3f}",
             f"{r.successes / r.n:.3f}", str(r.won), str(r.lost), f"{r.net:+d}", f"±{r.noise:.1f}",
             f"{r.p_value:.3g}", f"{r.ar_difference:+.1f} [{r.ar_interval[0]:+.1f}, {r.ar_interval[1]:+.1f}]")
            for r in c.rows]
    widths = [max(len(r[k]) for r in (head, *rows)) for k in range(len(head))]
    line = lambda r: "  ".join(v.ljust(w) for v, w in zip(r, widths)).rstrip()  # noqa: E731
    unpaired = "" if not (c.only_base or c.only_other) else (
        f"  (left out, played by one side only: {c.only_base} of the base's, {c.only_other} of its)")
    return "\n".join([f"{c.other} against {c.base}{unpaired}", line(head), line(tuple("-" * w for w in widths)),
                      *map(line, rows)])
