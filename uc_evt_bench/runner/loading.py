"""Finding an agent from the ``--agent`` argument: a registered name, ``module:Class``, ``file.py:Class``
or a model zip."""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import sys
from dataclasses import dataclass, replace
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from uc_evt_bench.agents.protocol import is_privileged
from uc_evt_bench.refusals import Refused

ENTRY_POINT_GROUP = "uc_evt_bench.agents"
# This repository's own agents, so they load before the package metadata
# lists them; every other name is looked up in the entry-point group.
BUILTIN = {
    "random": "baselines.random_agent:RandomAgent",
    "state-pid": "baselines.state_pid:StatePID",
    "bbox-pid": "baselines.bbox_pid:BBoxPID",
    "hievt": "uc_evt_bench.hievt.agent:HIEVTAgent",
}


class AgentLoadError(Refused):
    """The ``--agent`` argument does not name a loadable agent."""


@dataclass(frozen=True)
class AgentSpec:
    """What ``--agent`` named, and the ``module:attr``, file or zip it resolved to."""

    spec: str  # as the user wrote it
    target: str  # "module:attr", "/abs/file.py:attr" or "/abs/model.zip"
    source: str  # "builtin", "entry point (dist)", "module", "file" or "sb3 zip"
    kwargs: tuple[tuple[str, Any], ...] = ()  # sorted (name, value) pairs the class or function is called with


def registered_names() -> dict[str, str]:
    """Name -> target of every agent that can be named: the built-in table and the entry-point group."""
    names = {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}
    return {**names, **BUILTIN}


def resolve(spec: str, kwargs: dict | tuple[tuple[str, Any], ...] = ()) -> AgentSpec:
    """Turn ``--agent`` (and ``--agent-kwargs``: the keyword arguments its class or function is called with) into
    an :class:`AgentSpec`, without importing the agent yet."""
    found = _resolve(spec)
    pairs = tuple(sorted(dict(kwargs).items()))
    if pairs and found.source == "sb3 zip":
        raise AgentLoadError(f"agent {spec!r}: a model zip takes no --agent-kwargs (got {dict(pairs)})")
    return replace(found, kwargs=pairs)


def _resolve(spec: str) -> AgentSpec:
    if not isinstance(spec, str) or not spec.strip():
        raise AgentLoadError("--agent must be a registered name, module:Class, path/to/file.py:Class or model.zip")
    if spec.endswith(".zip"):
        path = Path(spec).expanduser()
        if not path.is_file():
            raise AgentLoadError(f"agent {spec!r}: no such model zip {path.resolve()}")
        return AgentSpec(spec, str(path.resolve()), "sb3 zip")
    if ":" in spec:
        where, _, attr = spec.rpartition(":")
        if not attr or not where:
            raise AgentLoadError(f"agent {spec!r}: expected module:Class or path/to/file.py:Class")
        if where.endswith(".py") or "/" in where or "\\" in where:
            path = Path(where).expanduser()
            if not path.is_file():
                raise AgentLoadError(f"agent {spec!r}: no such file {path.resolve()}")
            return AgentSpec(spec, f"{path.resolve()}:{attr}", "file")
        return AgentSpec(spec, spec, "module")
    if spec in BUILTIN:
        return AgentSpec(spec, BUILTIN[spec], "builtin")
    for ep in entry_points(group=ENTRY_POINT_GROUP, name=spec):
        dist = getattr(ep, "dist", None)
        return AgentSpec(spec, ep.value, f"entry point ({dist.name if dist else 'unknown'})")
    known = ", ".join(sorted(registered_names()))
    raise AgentLoadError(f"agent {spec!r} is not a registered name (known: {known}), nor module:Class, "
                         f"path/to/file.py:Class or model.zip; third-party agents register in the "
                         f"{ENTRY_POINT_GROUP!r} entry-point group")


def _import_target(target: str, spec: str) -> Any:
    where, _, attr = target.rpartition(":")
    try:
        if where.endswith(".py"):
            # One module name per file path, so two files called agent.py do not collide.
            name = "uc_evt_agent_" + hashlib.sha1(where.encode()).hexdigest()[:12]
            module = sys.modules.get(name)
            if module is None:
                file_spec = importlib.util.spec_from_file_location(name, where)
                module = importlib.util.module_from_spec(file_spec)
                sys.modules[name] = module
                try:
                    file_spec.loader.exec_module(module)
                except BaseException:  # as import does: a file that failed is not left half-made for the next load
                    del sys.modules[name]
                    raise
        else:
            module = importlib.import_module(where)
    except Exception as e:
        raise AgentLoadError(f"agent {spec!r}: importing {where} failed: {type(e).__name__}: {e}") from e
    obj = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise AgentLoadError(f"agent {spec!r}: {where} has no attribute {attr!r}")
        obj = getattr(obj, part)
    return obj


def build(agent_spec: AgentSpec) -> Any:
    """A fresh agent instance following the protocol (SB3 predictors come wrapped in ``SB3Agent``)."""
    from uc_evt_bench.agents.sb3 import SB3Agent, load_sb3_policy

    spec = agent_spec.spec
    if agent_spec.source == "sb3 zip":
        try:
            return SB3Agent(load_sb3_policy(agent_spec.target))
        except (ImportError, ValueError) as e:
            raise AgentLoadError(f"agent {spec!r}: {e}") from e
    obj = _import_target(agent_spec.target, spec)
    kwargs = dict(agent_spec.kwargs)
    if callable(obj) and (inspect.isclass(obj) or inspect.isfunction(obj)):
        try:
            obj = obj(**kwargs)
        except Exception as e:
            given = f"--agent-kwargs {kwargs}" if kwargs else "no arguments"
            raise AgentLoadError(f"agent {spec!r}: constructing {agent_spec.target} with {given} failed: "
                                 f"{type(e).__name__}: {e}") from e
    elif kwargs:
        raise AgentLoadError(f"agent {spec!r}: {agent_spec.target} is a {type(obj).__name__}, not a class or "
                             f"function, so it takes no --agent-kwargs (got {kwargs})")
    if callable(getattr(obj, "act", None)) and callable(getattr(obj, "reset", None)):
        return obj
    if callable(getattr(obj, "predict", None)):
        return SB3Agent(obj)
    raise AgentLoadError(f"agent {spec!r} ({type(obj).__name__}) has neither reset(seed) and act(observation) nor "
                         "SB3's predict(observation, state, episode_start, deterministic)")


def describe(agent_spec: AgentSpec, agent: Any) -> dict:
    """The ``agent`` block of the results file."""
    privileged = is_privileged(agent)
    name = getattr(agent, "name", None) or type(agent).__name__
    block = {"spec": agent_spec.spec, "target": agent_spec.target, "source": agent_spec.source, "name": str(name),
             "privileged": privileged, "ranked": not privileged}
    if agent_spec.kwargs:  # only when given, so that every earlier results file reads as it was written
        block["kwargs"] = dict(agent_spec.kwargs)
    return block
