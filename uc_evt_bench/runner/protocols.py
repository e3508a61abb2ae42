"""The evaluation protocols (the paper's Tables 1-3) and the fixed, seeded episodes they consist of.

Episode ``k`` of every condition uses seed ``seed + k`` (``seed`` defaults to
``EVALUATION_SEED``), so every agent meets exactly the same episodes, and the
conditions of one protocol are paired: the speed conditions differ only in speed.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Callable

from uc_evt_bench import registry
from uc_evt_bench.refusals import Refused

EVALUATION_SEED = 1_000_000  # far from the small seeds people train on
DEFAULT_CONDITION = "default"  # the label of the main protocol's single condition per scene
SPEED_SCENE = SWITCHES_SCENE = "UCEVT-FlexibleRoom-v0"


@dataclass(frozen=True)
class Condition:
    """One cell of a results table: a registered env and the env arguments that set the condition."""

    env_id: str
    label: str  # "default", "speed=2.0", "switches=1"
    env_kwargs: tuple[tuple[str, object], ...] = ()  # sorted (name, value) pairs passed to gym.make

    @property
    def key(self) -> str:
        """The aggregate key: the env id alone for the default condition, else ``env_id[label]``."""
        return self.env_id if self.label == DEFAULT_CONDITION else f"{self.env_id}[{self.label}]"


@dataclass(frozen=True)
class EpisodeJob:
    """One episode to run: the condition, its index within the condition, and its seed."""

    condition: Condition
    index: int
    seed: int
    extra_kwargs: tuple[tuple[str, object], ...] = ()  # --env-kwargs, applied to every condition

    @property
    def id(self) -> tuple[str, str, int]:
        """What makes an episode unique in a results file: (env id, condition, seed)."""
        return (self.condition.env_id, self.condition.label, self.seed)

    def env_kwargs(self) -> dict:
        return {**dict(self.condition.env_kwargs), **dict(self.extra_kwargs)}


@dataclass(frozen=True)
class Protocol:
    """A named set of conditions; ``episodes`` per condition unless ``--episodes`` says otherwise."""

    name: str
    default_scenes: Callable[[], list[str]]  # env ids when --scenes is "all"
    conditions: Callable[[str], list[Condition]]  # the conditions of one env id
    episodes: int = 50
    doc: str = field(default="", compare=False)


def _kw(**kwargs) -> tuple[tuple[str, object], ...]:
    return tuple(sorted(kwargs.items()))


PROTOCOLS = {
    "main": Protocol("main", lambda: registry.env_ids(),
                     lambda env: [Condition(env, DEFAULT_CONDITION, _kw(n_switches=4))],
                     doc="every registered scene, 4 instruction switches (Table 1)"),
    "speed": Protocol("speed", lambda: [SPEED_SCENE],
                      lambda env: [Condition(env, f"speed={v}", _kw(n_switches=4, target_speed_mps=v))
                                   for v in (0.5, 1.0, 2.0)],
                      doc="FlexibleRoom with the target at 0.5, 1.0, 2.0 m/s (Table 2)"),
    "switches": Protocol("switches", lambda: [SWITCHES_SCENE],
                         lambda env: [Condition(env, f"switches={n}", _kw(n_switches=n)) for n in (1, 2, 3, 4)],
                         doc="FlexibleRoom with 1, 2, 3, 4 instruction switches (Table 3)"),
}


def scene_ids(scenes: str | None, protocol: Protocol) -> list[str]:
    """Env ids from ``--scenes``: "all" (the protocol's), or a comma list of env ids or scene names."""
    if scenes in (None, "", "all"):
        return protocol.default_scenes()
    by_name = {}
    for row in registry.SCENES:
        for alias in (row.env_id, row.scene, row.env_id.split("-")[1]):
            by_name[alias.lower()] = row.env_id
    out = []
    for name in (s.strip() for s in scenes.split(",")):
        if name.lower() not in by_name:
            raise Refused(f"unknown scene {name!r}; registered: {', '.join(registry.env_ids())}")
        if by_name[name.lower()] not in out:
            out.append(by_name[name.lower()])
    return out


# env arguments a run's records would misreport if --env-kwargs set them
RUNNER_OWNED = {"scene": "the env id names the scene (--scenes)",
                "render_mode": "the runner renders nothing (python -m uc_evt_bench.video records episodes)"}


def parse_kwargs(text: str | None, option: str) -> tuple[tuple[str, object], ...]:
    """A command line's JSON object of keyword arguments (``option`` names it in the error) as sorted pairs."""
    if not text:
        return ()
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        raise Refused(f"{option} must be a JSON object, got {text!r}: {e}") from None
    if not isinstance(value, dict):
        raise Refused(f"{option} must be a JSON object, got {text!r}")
    return tuple(sorted(value.items()))


def parse_env_kwargs(text: str | None) -> tuple[tuple[str, object], ...]:
    """``--env-kwargs '{"max_steps": 100}'`` as sorted pairs; a bad value is a clear error."""
    return parse_kwargs(text, "--env-kwargs")


def make_jobs(protocol: str, scenes: str | None = "all", episodes: int | None = None, seed: int = EVALUATION_SEED,
              env_kwargs: tuple[tuple[str, object], ...] = ()) -> list[EpisodeJob]:
    """Every episode of a run, in table order: scene, then condition, then episode index."""
    if protocol not in PROTOCOLS:
        raise Refused(f"unknown protocol {protocol!r}; choose one of {', '.join(PROTOCOLS)}")
    proto = PROTOCOLS[protocol]
    n = proto.episodes if episodes is None else episodes
    if not (isinstance(n, int) and n > 0):
        raise Refused(f"--episodes must be a positive integer, got {n!r}")
    if not isinstance(seed, int) or seed < 0:
        raise Refused(f"--seed must be a non-negative integer, got {seed!r}")
    conditions = [cond for env_id in scene_ids(scenes, proto) for cond in proto.conditions(env_id)]
    owned = sorted({k for k, _ in env_kwargs} & set(RUNNER_OWNED))
    if owned:
        raise Refused(f"--env-kwargs may not set {', '.join(owned)}: {'; '.join(RUNNER_OWNED[k] for k in owned)}")
    clash = sorted({k for k, _ in env_kwargs} & {k for c in conditions for k, _ in c.env_kwargs})
    if clash:
        raise Refused(f"--env-kwargs may not set {', '.join(clash)}: the {protocol!r} protocol fixes them")
    return [EpisodeJob(cond, k, seed + k, env_kwargs)
            for cond in conditions for k in range(n)]
