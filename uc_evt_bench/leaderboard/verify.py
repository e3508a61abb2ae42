"""``verify``: is a submission what it claims? Schema, the protocol's exact seeds, recomputed aggregates, replays.

1. Shape: ``submission.json`` and each results file (:mod:`.schema`), at the
   runner's ``SCHEMA_VERSION``.
2. Episodes: exactly the episodes :func:`uc_evt_bench.runner.protocols.make_jobs`
   gives for the run's settings, with the leaderboard's seed: none missing,
   none extra, none twice. A run shorter than the full protocol (fewer
   episodes or scenes, env arguments) is rejected unless the metadata says
   ``"partial": true``; it is then shown but never ranked.
3. Aggregates: recomputed from the records with ``uc_evt_bench.runner.metrics``;
   any reported figure that differs rejects the submission.
4. Replay (when the agent loads here; with ``require_replay`` it must): a random sample of episodes is
   played again from its seed; length, end reason and schedule must be
   identical and the return equal within ``RETURN_TOLERANCE``. That holds on
   the CPU kind the file was made on (``versions.cpu``), and on any x86 CPU for
   a file made with ``MKL_CBWR=COMPATIBLE`` (``versions.mkl_cbwr``) when verify
   runs with it too. Otherwise, or where the file does not say, a network's
   float rounding may differ and a trajectory part from its record: a replay
   that differs is then a note, not a problem, unless ``submission.json`` says
   ``"replays_on_any_cpu": true``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from uc_evt_bench import registry
from uc_evt_bench.agents.protocol import is_privileged
from uc_evt_bench.leaderboard import schema
from uc_evt_bench.leaderboard.schema import RETURN_TOLERANCE, Problem
from uc_evt_bench.leaderboard.traces import check_traces
from uc_evt_bench.runner.episode import AgentError, Clock
from uc_evt_bench.runner.executors import EpisodeWorker
from uc_evt_bench.runner.loading import AgentLoadError, build, resolve
from uc_evt_bench.runner.metrics import aggregate
from uc_evt_bench.runner.mkl_branch import blas_mode, mkl_instructions
from uc_evt_bench.runner.protocols import EVALUATION_SEED, PROTOCOLS, make_jobs
from uc_evt_bench.runner.results import cpu_kind, is_x86_kind, record_id

AGGREGATE_TOLERANCE = 1e-9  # relative: the aggregates are recomputed by the same code from the same numbers
AGGREGATE_FIELDS = ("n", "AR", "EL", "SR", "AR_ci", "EL_ci", "SR_ci")


@dataclass
class Submission:
    """A submission folder as read from disk: metadata, results documents by protocol, optional traces."""

    folder: Path
    meta: dict
    docs: dict[str, dict] = field(default_factory=dict)
    traces: dict | None = None

    @property
    def name(self) -> str:
        return self.folder.name


@dataclass
class Report:
    """What ``verify`` found: problems reject the submission; notes are for information."""

    folder: Path
    problems: list[Problem] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    partial: bool = False
    submission: Submission | None = None  # as read, when it could be read

    @property
    def accepted(self) -> bool:
        return not self.problems

    def summary(self) -> str:
        head = (f"REJECTED {self.folder} ({len(self.problems)} problem{'s' * (len(self.problems) != 1)})"
                if self.problems else f"ok {self.folder}" + (" (partial: shown, never ranked)" if self.partial else ""))
        return "\n".join([head] + [f"  - {p}" for p in self.problems] + [f"  note: {n}" for n in self.notes])


def load_submission(folder: Path) -> tuple[Submission | None, list[Problem]]:
    """Read a folder; any unreadable or malformed file is a problem and the submission is not returned."""
    folder = Path(folder)
    where = str(folder / schema.METADATA_FILE)
    meta, problems = schema.read_json(folder / schema.METADATA_FILE, where)
    if problems:
        return None, problems
    problems = schema.check_metadata(meta, where)
    if problems:
        return None, problems
    sub = Submission(folder, meta)
    for protocol, name in meta["results"].items():
        doc, read = schema.read_json(folder / name, str(folder / name))
        problems += read or schema.check_results_shape(doc, str(folder / name))
        if not read:
            sub.docs[protocol] = doc
    if meta.get("traces"):
        sub.traces, read = schema.read_json(folder / meta["traces"], str(folder / meta["traces"]))
        problems += read
    return (None if problems else sub), problems


def deviations(run: dict) -> list[str]:
    """How a run's settings differ from the full leaderboard protocol (empty for a full run)."""
    proto = PROTOCOLS[run["protocol"]]
    out = []
    if run["episodes"] != proto.episodes:
        out.append(f"{run['episodes']} episodes per condition, not {proto.episodes}")
    if run["scenes"] != proto.default_scenes():
        out.append(f"{len(run['scenes'])} of the protocol's {len(proto.default_scenes())} scenes")
    if run["env_kwargs"]:
        out.append(f"env arguments {run['env_kwargs']}")
    return out


def check_episodes(doc: dict, protocol: str, where: str) -> list[Problem]:
    """The records are exactly the protocol's episodes for the run's settings, each once, with the right seed."""
    run = doc["run"]
    if run["protocol"] != protocol:
        return [Problem(f"{where}: run.protocol", f"is {run['protocol']!r} but submission.json lists the file "
                                                  f"under {protocol!r}")]
    if run["seed"] != EVALUATION_SEED:
        return [Problem(f"{where}: run.seed", f"is {run['seed']}; leaderboard runs use the default seed "
                                              f"{EVALUATION_SEED} (episode k has seed {EVALUATION_SEED} + k)")]
    if not run["scenes"] or not all(isinstance(s, str) for s in run["scenes"]):
        return [Problem(f"{where}: run.scenes", f"must list the env ids run, got {run['scenes']!r}")]
    try:
        jobs = make_jobs(protocol, ",".join(run["scenes"]), run["episodes"], run["seed"],
                         tuple(sorted(run["env_kwargs"].items())))
    except ValueError as e:
        return [Problem(f"{where}: run", f"does not define a run of the {protocol!r} protocol: {e}")]
    expected = {job.id: job for job in jobs}
    out, seen = [], {}
    for k, r in enumerate(doc["episodes"]):
        rid, at = record_id(r), f"{where}: episodes[{k}]"
        if rid in seen:
            out.append(Problem(at, f"duplicated episode: {rid[0]} [{rid[1]}] seed {rid[2]} "
                                   f"is also episodes[{seen[rid]}]"))
            continue
        seen[rid] = k
        job = expected.get(rid)
        if job is None:
            out.append(Problem(at, f"{rid[0]} [{rid[1]}] seed {rid[2]} is not an episode of this run (expected seeds "
                                   f"{run['seed']}..{run['seed'] + run['episodes'] - 1} per condition)"))
            continue
        horizon = job.env_kwargs().get("max_steps", registry.MAX_EPISODE_STEPS)
        for key, want in (("index", job.index), ("env_kwargs", job.env_kwargs()), ("max_steps", horizon),
                          ("env_version", registry.VERSION)):
            if r.get(key) != want:
                out.append(Problem(f"{at}.{key}", f"is {r.get(key)!r}, the protocol gives {want!r}"))
    missing = [rid for rid in expected if rid not in seen]
    if missing:
        shown = ", ".join(f"{e} [{c}] seed {s}" for e, c, s in missing[:5]) + (" ..." if len(missing) > 5 else "")
        out.append(Problem(f"{where}: episodes", f"{len(missing)} of the protocol's {len(expected)} episodes are "
                                                 f"missing: {shown}"))
    if doc["n_expected"] != len(expected) or doc["complete"] != (not missing):
        out.append(Problem(f"{where}: complete/n_expected", f"say {doc['complete']}/{doc['n_expected']}, the "
                                                            f"protocol has {len(expected)} episodes"))
    return out


def _close(a, b) -> bool:
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return math.isclose(a, b, rel_tol=AGGREGATE_TOLERANCE, abs_tol=1e-12)
    return a == b


def check_aggregates(doc: dict, where: str) -> list[Problem]:
    """Every reported aggregate equals the one recomputed from the records."""
    recomputed = aggregate(doc["episodes"]) if doc["episodes"] else {}
    reported = doc["aggregates"]
    out = [Problem(f"{where}: aggregates", f"missing {key!r}, which the records have") for key in recomputed
           if key not in reported]
    out += [Problem(f"{where}: aggregates[{key!r}]", "has no episodes in the records") for key in reported
            if key not in recomputed]
    for key in recomputed.keys() & reported.keys():
        for name in AGGREGATE_FIELDS:
            got, want = reported[key].get(name) if isinstance(reported[key], dict) else None, recomputed[key][name]
            if not _close(got, want):
                out.append(Problem(f"{where}: aggregates[{key!r}].{name}",
                                   f"reported {got!r}, recomputed {want!r} from {recomputed[key]['n']} episodes"))
    return out


def check_agent(sub: Submission, protocol: str, doc: dict, where: str) -> list[Problem]:
    """The metadata agrees with what the results file says about the agent and the package."""
    out = []
    if doc["agent"]["privileged"] != sub.meta["privileged"]:
        out.append(Problem(f"{where}: agent.privileged", f"is {doc['agent']['privileged']}, submission.json says "
                                                         f"{sub.meta['privileged']}"))
    if doc["agent"]["ranked"] == doc["agent"]["privileged"]:
        out.append(Problem(f"{where}: agent.ranked", "a privileged agent is never ranked, any other one is"))
    made_with = doc["versions"].get("uc-evt-bench")
    if made_with != sub.meta["package_version"]:
        out.append(Problem(f"{where}: versions.uc-evt-bench", f"is {made_with!r}, submission.json says "
                                                              f"{sub.meta['package_version']!r}"))
    return out


def replay(sub: Submission, protocol: str, n: int, rng: np.random.Generator,
           require_replay: bool = False) -> tuple[list[Problem], list[str]]:
    """Play ``n`` randomly chosen episodes again; the records must come out the same. A file whose agent does not
    load here is a note, or with ``require_replay`` a problem (so a broken agent cannot pass as uninstalled); a
    ``--realtime`` run is never replayed (docs/leaderboard.md: accepted, but its measured latency does not
    reproduce)."""
    doc, where = sub.docs[protocol], str(sub.folder / sub.meta["results"][protocol])
    spec_text = sub.meta.get("agent") or doc["agent"]["spec"]
    if doc["run"]["realtime"]:
        return [], [f"{where}: not replayed: measured real-time latency does not reproduce"]
    try:
        spec = resolve(spec_text, doc["agent"].get("kwargs", {}))  # the run's --agent-kwargs, if it had any
        agent = build(spec)  # every import or construction error comes as an AgentLoadError
    except AgentLoadError as e:
        why = f"agent {spec_text!r} does not load here ({str(e).splitlines()[0]})"
        if require_replay:
            return [Problem(where, f"cannot be replayed, and --require-replay holds it to a replay: {why}")], []
        return [], [f"{where}: not replayed: {why}"]
    if is_privileged(agent) != doc["agent"]["privileged"]:
        return [Problem(where, f"agent {spec_text!r} has privileged={is_privileged(agent)} here, the file says "
                               f"{doc['agent']['privileged']}")], []
    run = doc["run"]
    jobs = {job.id: job for job in make_jobs(protocol, ",".join(run["scenes"]), run["episodes"], run["seed"],
                                             tuple(sorted(run["env_kwargs"].items())))}
    records = doc["episodes"]
    picked = sorted(rng.choice(len(records), size=min(n, len(records)), replace=False).tolist())
    worker = EpisodeWorker(spec, Clock(latency_s=run["latency_s"]), agent)
    out, parted = [], []  # parted: what the agent's actions decide, which float rounding may change
    try:
        for k in picked:
            old = records[k]
            at = f"{where}: episodes[{k}] ({old['env_id']} [{old['condition']}] seed {old['seed']})"
            try:
                new = worker.run(jobs[record_id(old)])
            except Exception as e:  # the agent's own error: this submission is rejected, the others still verified
                said = (str(e).splitlines() or [""])[0]  # AgentError names the agent and what it raised
                said = said if isinstance(e, AgentError) else f"{type(e).__name__}: {said}"
                out.append(Problem(at, f"the replay failed: {said} (the recorded run finished the episode)"))
                break
            if new["schedule"] != old["schedule"]:  # the env's draw from the seed: the same on every CPU
                out.append(Problem(at, f"replay gives schedule {str(new['schedule'])[:80]}, the record says "
                                       f"{str(old['schedule'])[:80]}"))
            for key in ("length", "end_reason"):
                if new[key] != old[key]:
                    parted.append(Problem(at, f"replay gives {key} {new[key]}, the record says {old[key]}"))
            if abs(new["return"] - old["return"]) > RETURN_TOLERANCE:
                parted.append(Problem(at, f"replay gives return {new['return']!r}, the record says {old['return']!r}"))
    finally:
        for env in worker.envs.values():
            env.close()
    notes = [f"{where}: replayed episodes {picked} with agent {spec_text!r}"]
    differs = rounding_differs(doc["versions"])
    if differs is None or sub.meta.get("replays_on_any_cpu", False):
        return out + parted, notes
    return out, notes + [f"{p} ({differs}, so not counted)" for p in parted]


def rounding_differs(versions: dict) -> str | None:
    """None when a network here rounds as it did where the file was made (the same CPU kind and MKL settings,
    or any two x86 CPUs with MKL held to its COMPATIBLE branch, ``runner.mkl_branch.blas_mode``); else how they
    differ."""
    made_on, mode, cap = versions.get("cpu"), versions.get("mkl_cbwr"), versions.get("mkl_instructions")
    here = cpu_kind()
    if mode == blas_mode():
        if mode == "COMPATIBLE" and (made_on == here or (is_x86_kind(made_on) and is_x86_kind(here))):
            return None  # one branch whatever instruction set MKL may use
        if mode != "COMPATIBLE" and made_on == here and cap == mkl_instructions():
            return None
    why = f"made on CPU {made_on or '(not recorded)'}, replayed on {here}"
    if mode != blas_mode():
        why += f"; made with MKL_CBWR={mode or '(unset)'}, replayed with {blas_mode() or '(unset)'}"
    elif cap != mkl_instructions():
        why += (f"; made with MKL_ENABLE_INSTRUCTIONS={cap or '(unset)'}, "
                f"replayed with {mkl_instructions() or '(unset)'}")
    return why


def verify(folder: Path, replays: int = 3, replay_seed: int | None = None, require_replay: bool = False) -> Report:
    """All checks on one submission folder; ``replays`` episodes per results file are replayed (0: none).
    ``require_replay``: a results file whose agent does not load here rejects the submission (CI's setting)."""
    if require_replay and replays <= 0:
        raise ValueError(f"require_replay needs episodes to replay: replays must be >= 1, got {replays}")
    report = Report(Path(folder))
    sub, report.problems = load_submission(folder)
    report.submission = sub
    if sub is None:
        return report
    for protocol, doc in sub.docs.items():
        where = str(sub.folder / sub.meta["results"][protocol])
        report.problems += check_episodes(doc, protocol, where) + check_aggregates(doc, where)
        report.problems += check_agent(sub, protocol, doc, where)
        if doc["run"]["protocol"] in PROTOCOLS and deviations(doc["run"]):
            report.partial = True
            if not sub.meta.get("partial", False):
                report.problems.append(Problem(where, f"is not a full {protocol!r} protocol run ("
                                               f"{'; '.join(deviations(doc['run']))}); a shorter run may only be "
                                               "submitted with \"partial\": true in submission.json"))
    if sub.traces is not None:
        report.problems += check_traces(sub.traces, sub.docs, str(sub.folder / sub.meta["traces"]))
    if report.problems or replays <= 0:
        return report
    if replay_seed is None:  # a fresh sample each time, so a submitter cannot know which episodes are replayed
        replay_seed = int(np.random.SeedSequence().entropy % 2**32)
    rng = np.random.default_rng(replay_seed)
    report.notes.append(f"replay sample drawn with --replay-seed {replay_seed}")
    for protocol in sub.docs:
        problems, notes = replay(sub, protocol, replays, rng, require_replay)
        report.problems += problems
        report.notes += notes
    return report


def submission_folders(path: Path) -> list[Path]:
    """``path`` itself if it is a submission, else every sub-folder of it (each must be one), sorted."""
    path = Path(path)
    if (path / schema.METADATA_FILE).exists() or not path.is_dir():
        return [path]
    return sorted(p for p in path.iterdir() if p.is_dir() and not p.name.startswith("."))
