"""The shapes a submission must have: its metadata file and the runner's results file, checked key by key.

A submission is a folder holding ``submission.json`` (:data:`METADATA_FIELDS`)
and one results file per protocol it ran (gzip-compressed when its name ends in ``.gz``), as written by
``python -m uc_evt_bench.run`` (docs/runner.md, ``schema_version``
:data:`uc_evt_bench.runner.results.SCHEMA_VERSION`), and optionally a
``traces.json`` written by ``python -m uc_evt_bench.video --trace``.
Every check returns :class:`Problem` rows that say what is wrong and where.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from uc_evt_bench import jsonfile
from uc_evt_bench.runner.protocols import PROTOCOLS
from uc_evt_bench.runner.results import SCHEMA_VERSION

METADATA_FILE = "submission.json"
METADATA_VERSION = 1
NUMBER = (int, float)
# field -> (accepted types, required, meaning); None in the types means null is allowed.
METADATA_FIELDS: dict[str, tuple[tuple, bool, str]] = {
    "metadata_version": ((int,), True, f"{METADATA_VERSION}"),
    "name": ((str,), True, "the agent's name as shown on the leaderboard"),
    "authors": ((list,), True, "list of author names"),
    "link": ((str, type(None)), True, "paper, code or project page (null if none)"),
    "description": ((str,), True, "one or two sentences: what the agent is"),
    "privileged": ((bool,), True, "true if the agent reads ground truth (info); such agents are never ranked"),
    "model": ((str, type(None)), True, "the language model and/or weights it uses (null if none)"),
    "package_version": ((str,), True, "the uc-evt-bench version the results were made with"),
    "agent": ((str, type(None)), True, "the --agent spec that replays it (a registered name or module:Class)"),
    "results": ((dict,), True, "protocol -> results file in this folder, e.g. {\"main\": \"main.json.gz\"}"),
    "partial": ((bool,), False, "true if a run is shorter than the full protocol (shown, never ranked)"),
    "traces": ((str, type(None)), False, "a traces file in this folder (goal-switch plot), or null"),
    "replays_on_any_cpu": ((bool,), False, "true if the agent's episodes replay identically on every CPU kind (no "
                                           "float kernels that round by CPU): verify then counts a replay that "
                                           "differs on any CPU"),
    "notes": ((str, type(None)), False, "anything a reader should know (e.g. how many episodes a partial run has)"),
}
RESULTS_KEYS = {"schema_version": (int,), "agent": (dict,), "run": (dict,), "versions": (dict,), "complete": (bool,),
                "n_expected": (int,), "episodes": (list,), "aggregates": (dict,)}
AGENT_KEYS = {"spec": (str,), "name": (str,), "privileged": (bool,), "ranked": (bool,)}
RUN_KEYS = {"protocol": (str,), "scenes": (list,), "episodes": (int,), "seed": (int,), "env_kwargs": (dict,),
            "realtime": (bool,), "latency_s": (int, float, type(None))}
RECORD_KEYS = {"env_id": (str,), "condition": (str,), "env_kwargs": (dict,), "index": (int,), "seed": (int,),
               "max_steps": (int,), "length": (int,), "return": NUMBER, "end_reason": (str,), "schedule": (list,)}
END_REASONS = ("lost", "collision", "max_steps")
RETURN_TOLERANCE = 1e-6  # a replayed return may differ from its record by float summation on another CPU only


@dataclass(frozen=True)
class Problem:
    """One reason to reject a submission: the file and place (``where``) and what is wrong."""

    where: str
    what: str

    def __str__(self) -> str:
        return f"{self.where}: {self.what}"


def _typed(value, types) -> bool:
    # bool is an int in Python; a count or a seed given as true/false is still wrong.
    return isinstance(value, types) and not (isinstance(value, bool) and bool not in types)


def check_keys(obj, keys: dict[str, tuple], where: str) -> list[Problem]:
    """Each key of ``keys`` present in the dict ``obj`` with one of its types."""
    if not isinstance(obj, dict):
        return [Problem(where, f"expected an object, found {type(obj).__name__}")]
    out = []
    for key, types in keys.items():
        if key not in obj:
            out.append(Problem(where, f"missing key {key!r}"))
        elif not _typed(obj[key], types):
            names = "/".join("null" if t is type(None) else t.__name__ for t in types)
            out.append(Problem(f"{where}.{key}", f"expected {names}, found {json.dumps(obj[key])[:60]}"))
    return out


def read_json(path: Path, where: str) -> tuple[object | None, list[Problem]]:
    try:
        return jsonfile.read_json(path), []
    except FileNotFoundError:
        return None, [Problem(where, "file not found")]
    except jsonfile.READ_ERRORS as e:
        return None, [Problem(where, f"not readable JSON: {e}")]


def check_metadata(meta, where: str) -> list[Problem]:
    """The metadata file's fields and types; results files must be plain names inside the folder."""
    if not isinstance(meta, dict):
        return [Problem(where, "expected a JSON object")]
    if "metadata_version" in meta and meta["metadata_version"] != METADATA_VERSION:
        return [Problem(f"{where}.metadata_version",
                        f"is {meta['metadata_version']!r}; this verifier knows version {METADATA_VERSION}")]
    out = []
    for key, (types, required, _) in METADATA_FIELDS.items():
        if key not in meta:
            if required:
                out.append(Problem(where, f"missing field {key!r}"))
        elif not _typed(meta[key], types):
            out.append(Problem(f"{where}.{key}", f"has the wrong type ({type(meta[key]).__name__})"))
    unknown = sorted(set(meta) - set(METADATA_FIELDS))
    if unknown:
        out.append(Problem(where, f"unknown fields {unknown}; known: {sorted(METADATA_FIELDS)}"))
    if isinstance(meta.get("authors"), list) and not (meta["authors"]
                                                      and all(isinstance(a, str) for a in meta["authors"])):
        out.append(Problem(f"{where}.authors", "must be a non-empty list of names"))
    files = meta.get("results") if isinstance(meta.get("results"), dict) else {}
    if isinstance(meta.get("results"), dict) and not files:
        out.append(Problem(f"{where}.results", "names no results file"))
    for protocol, name in files.items():
        if protocol not in PROTOCOLS:
            out.append(Problem(f"{where}.results.{protocol}", f"unknown protocol; known: {', '.join(PROTOCOLS)}"))
        if not (isinstance(name, str) and name and Path(name).name == name):
            out.append(Problem(f"{where}.results.{protocol}", f"must be a file name in the folder, got {name!r}"))
    traces = meta.get("traces")
    if isinstance(traces, str) and Path(traces).name != traces:
        out.append(Problem(f"{where}.traces", f"must be a file name in the folder, got {traces!r}"))
    return out


def check_results_shape(doc, where: str) -> list[Problem]:
    """The results file's version and the keys and types the verifier reads (unknown keys are ignored)."""
    if not isinstance(doc, dict):
        return [Problem(where, "expected a JSON object")]
    if doc.get("schema_version") != SCHEMA_VERSION:
        return [Problem(f"{where}: schema_version", f"is {doc.get('schema_version')!r}; this verifier reads "
                        f"schema_version {SCHEMA_VERSION} (docs/runner.md); rerun with this uc-evt-bench")]
    out = check_keys(doc, RESULTS_KEYS, where)
    if out:
        return out
    out += check_keys(doc["agent"], AGENT_KEYS, f"{where}: agent")
    out += check_keys(doc["run"], RUN_KEYS, f"{where}: run")
    for k, record in enumerate(doc["episodes"]):
        problems = check_keys(record, RECORD_KEYS, f"{where}: episodes[{k}]")
        out += problems
        if not problems:
            out += _check_record(record, f"{where}: episodes[{k}] ({record['env_id']} [{record['condition']}] "
                                         f"seed {record['seed']})")
    return out


def _check_record(r: dict, where: str) -> list[Problem]:
    """A record agrees with itself: its length, horizon, end reason and schedule."""
    out = []
    if not 0 < r["length"] <= r["max_steps"]:
        out.append(Problem(where, f"length {r['length']} is outside 1..max_steps ({r['max_steps']})"))
    if r["end_reason"] not in END_REASONS:
        out.append(Problem(where, f"end_reason {r['end_reason']!r} is not one of {END_REASONS}"))
    elif r["end_reason"] == "max_steps" and r["length"] < r["max_steps"]:
        # (A loss or a collision may end an episode on its last step: the env reports the termination, and
        # the episode still counts as reaching the horizon, uc_evt_bench.runner.metrics.)
        out.append(Problem(where, f"end_reason {r['end_reason']!r} does not fit length {r['length']} of "
                                  f"{r['max_steps']}"))
    rows = r["schedule"]
    if not rows or not all(isinstance(row, list) and len(row) == 4 for row in rows) or rows[0][0] != 0:
        out.append(Problem(where, "schedule must be [[step, instruction, rho*, theta*], ...] starting at step 0"))
    elif "n_switches" in r["env_kwargs"] and len(rows) != r["env_kwargs"]["n_switches"] + 1:
        out.append(Problem(where, f"schedule has {len(rows) - 1} switches, the condition has "
                                  f"{r['env_kwargs']['n_switches']}"))
    return out
