"""How an agent loses the target, and how far from the goal distance it holds it: a replay diagnostic.

Runs an agent on a protocol's seeded episodes (``uc_evt_bench.runner.replay``: the runner's jobs, env and seeds,
so each one is the episode a results file of that run holds) and reads the ground truth the agent never sees.
For every episode that ends "lost" it names why the target stopped counting as visible at the start of the
final unseen stretch:

- ``beyond 7.5 m``: in view but more than 750 cm away (the env's visibility range);
- ``out of the side``: more than 45° off the heading;
- ``hidden in view``: within range and angle, but no target pixels (behind an obstacle or a person).

Of the losses hidden in view it counts those where the tracker ended the final unseen stretch within
``STILL_M`` of where the stretch began (pressed against an obstacle, or turning on the spot), and the same of
the losses beyond 7.5 m (a tracker held by an obstacle while the target walks out of range). How the
losses ended: hidden in view with the target still within 45° of the heading and no walkable straight line
to it (the tracker faces it and does not go round), and any loss that ended with the target more than 90°
off the heading (a search that turned past it). Of the losses hidden in view it names what hid the target: the
category (obstacle, wall, vehicle, another person) with the most pixels of the mask, at the start of that stretch,
inside the box where a standing person at the target's distance and bearing would show. It also reports the held
distance: the median of rho - rho* [cm] over the steps where the target is visible. A positive value is a tracker
that hangs back from the instruction's distance.

    python scripts/loss_causes.py --agent hievt --scenes Suburb,DesertRuins --episodes 10 --seed 7000000

``--hand-over hidden`` asks what a privileged search would leave: on every step whose mask shows no target pixel the
planned oracle (``uc_evt_bench.planned_oracle.PlannedOracle``, which walks the target's footsteps or plans round
what is in the way) drives instead of the agent. Both act on every step, so the agent's memory and the oracle's
footprints stay in step, and the agent takes over again as soon as the target shows. The losses left are those
the agent makes with the target in its mask. ``--hand-over hidden+pinned`` also lets the oracle drive for 2 s once
0.5 s of the agent's forward commands have not moved the tracker (the true position says so). ``handed over`` is
the share of steps the oracle drove. ``--hand-over blocked`` asks what going round what blocks the straight way
would give: the oracle also drives whenever it would itself leave the PID for its chase (the target out of the env's
view, or the straight walk to it blocked on the map, people on it counted); ``--hand-over blocked-in-mask`` instead
whenever the mask shows something on the straight walk (``uc_evt_bench.hievt.corridor.BlockedWalkWatch``, the test
an agent can make).

``--agent-kwargs`` is the runner's (a JSON object for the agent's class or function, e.g. a training run's weights for
``hievt``); ``--workers N`` replays the episodes in N processes, with the same rows as one. ``--out F.json`` also
writes every episode's row (its end, the loss's cause and what hid the target), so the episodes of one kind can be
watched: ``python -m uc_evt_bench.video --agent A --protocol P --scenes ENV_ID --condition CONDITION --episodes
INDEX --seed SEED`` with the row's ``env_id``, ``condition`` and ``index`` and the file's ``seed``.
"""

from __future__ import annotations

import argparse
import collections
import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import uc_evt_bench  # noqa: F401  (registers the envs)
from uc_evt_bench.agents.protocol import act_function, attach_function
from uc_evt_bench.geometry import clip_bbox, polar_to_bbox
from uc_evt_bench.hievt.corridor import BlockedWalkWatch
from uc_evt_bench.jsonfile import write_json
from uc_evt_bench.planned_oracle import PlannedOracle
from uc_evt_bench.runner.loading import build, resolve
from uc_evt_bench.refusals import Refused
from uc_evt_bench.runner.protocols import EVALUATION_SEED, make_jobs, parse_kwargs
from uc_evt_bench.runner.replay import EpisodeReplay
from uc_evt_bench.task.reward import RHO_MAX_CM, VIEW_HALF_ANGLE_DEG
from uc_evt_bench.world import categories
from uc_evt_bench.world.camera import target_box

CAUSES = ("beyond 7.5 m", "out of the side", "hidden in view")
HIDERS = ("obstacle", "wall", "vehicle", "person")  # what can stand between the camera and the target
HAND_OVERS = ("hidden", "hidden+pinned", "blocked", "blocked-in-mask")
BLOCKED_BY = {"blocked": "map", "blocked-in-mask": "mask"}  # who says the straight walk is blocked
STILL_M = 0.2  # a tracker that got no farther than this over the final unseen stretch held still
ROW_KEYS = ("end", "length", "success", "cause", "hidden_behind", "hidden_still", "beyond_still", "faces_hidden",
            "turned_past", "handed_over")  # what --out keeps of each replay (not the per-step offsets)


def loss_cause(rho_cm: float, theta_deg: float) -> str:
    """Why the env counts a target at (rho, theta) as unseen: the first of its three conditions that fails."""
    if abs(theta_deg) > VIEW_HALF_ANGLE_DEG:
        return "out of the side"
    if rho_cm > RHO_MAX_CM:
        return "beyond 7.5 m"
    return "hidden in view"


def hidden_behind(mask: np.ndarray, rho_cm: float, theta_deg: float) -> str | None:
    """What hides a target at (rho, theta) in ``mask``: the one of ``HIDERS`` with the most pixels inside the box
    where a standing person there would show (the first in ``HIDERS`` on a tie); None if none of them is there."""
    size = mask.shape[0]
    cx, cy, w, h = clip_bbox(polar_to_bbox(rho_cm, theta_deg))
    x0, x1 = int(math.floor((cx - w / 2) * size)), int(math.ceil((cx + w / 2) * size))
    y0, y1 = int(math.floor((cy - h / 2) * size)), int(math.ceil((cy + h / 2) * size))
    patch = mask[y0:y1, x0:x1]
    counts = [int(np.all(patch == categories.PALETTE[categories.BY_NAME[name]], axis=-1).sum()) for name in HIDERS]
    return HIDERS[int(np.argmax(counts))] if max(counts) > 0 else None


def final_unseen_start(visible: list[bool]) -> int:
    """Index of the first step of the trailing run of unseen steps (len(visible) if the last step is seen)."""
    k = len(visible)
    while k > 0 and not visible[k - 1]:
        k -= 1
    return k


def held_still(positions: list[tuple[float, float]], start: int) -> bool:
    """The tracker ended within ``STILL_M`` of where it was at step ``start``."""
    return math.dist(positions[start], positions[-1]) <= STILL_M


def faces_hidden_target(cause: str | None, end_theta_deg: float, straight_way: bool) -> bool:
    """A loss hidden in view that ended with the target within 45° of the heading and nothing but a way
    round to it."""
    return cause == "hidden in view" and abs(end_theta_deg) <= VIEW_HALF_ANGLE_DEG and not straight_way


class HandOver:
    """``agent``, but the planned oracle of ``env`` drives while the mask shows no target and, with ``pinned``, for
    ``PINNED_DRIVE_STEPS`` once the agent's forward commands have not moved the tracker for ``PINNED_STEPS``
    (privileged: the tracker's true position says it did not move). With ``blocked="map"`` it also drives whenever
    it chases (it would leave the PID: the straight walk blocked on the map, or the target out of the env's view);
    with ``blocked="mask"`` whenever the mask's corridor test says the straight walk is blocked."""

    privileged = True
    PINNED_STEPS, PINNED_MOVE_M, PINNED_FORWARD = 5, 0.01, 0.5  # 0.5 s of forward > 0.5 moving < 1 cm a step
    PINNED_DRIVE_STEPS = 20  # then the oracle drives for 2 s

    def __init__(self, agent, env, pinned: bool = False, blocked: str | None = None):
        if blocked not in (None, "map", "mask"):
            raise ValueError(f"blocked must be None, 'map' or 'mask', got {blocked!r}")
        self.agent_act, self.agent, self.oracle, self.pinned = act_function(agent), agent, PlannedOracle(env), pinned
        self.blocked, self.watch, self.handed_over = blocked, BlockedWalkWatch(), 0

    def reset(self, seed: int | None = None) -> None:
        self.agent.reset(seed=seed)
        self.watch.reset()
        self.seed, self.handed_over = seed, 0
        self.last_xy, self.last_forward, self.still, self.driving_left = None, 0.0, 0, 0

    def attach(self, env) -> None:
        """After the env's reset: the oracle reads the new layout (and a privileged agent gets its own call)."""
        self.oracle.reset(self.seed)
        agent_attach = attach_function(self.agent)
        if agent_attach is not None:
            agent_attach(env)

    def act(self, observation, info):
        learned, planned = self.agent_act(observation, info), self.oracle.act(observation, info)
        box = target_box(observation["mask"])
        blocked = (self.blocked == "map" and self.oracle.chasing
                   or self.blocked == "mask" and self.watch.update(observation["mask"], box))
        if self.pinned and self._pinned_now() or box is None or blocked:
            self.handed_over += 1
            return planned
        self.last_forward = float(learned[0])
        return learned

    def _pinned_now(self) -> bool:
        """Whether the oracle drives this step for a pinned tracker (counting the agent's blocked forward steps)."""
        tracker = self.oracle.world.tracker
        xy, last, self.last_xy = (tracker.x, tracker.y), self.last_xy, (tracker.x, tracker.y)
        pushed = self.last_forward > self.PINNED_FORWARD
        blocked = last is not None and math.dist(xy, last) < self.PINNED_MOVE_M and pushed
        self.still = self.still + 1 if blocked else 0
        if self.still >= self.PINNED_STEPS:
            self.driving_left, self.still = self.PINNED_DRIVE_STEPS, 0
        self.last_forward = 0.0  # until the agent's own command is taken again
        if self.driving_left > 0:
            self.driving_left -= 1
            return True
        return False


def replay(agent, job, hand_over: str | None = None) -> dict:
    """One episode: its end reason, the cause of a loss, and rho - rho* on every visible step; with ``hand_over``
    (one of ``HAND_OVERS``) the planned oracle drives as ``HandOver`` says."""
    episode = EpisodeReplay(agent, job)
    if hand_over is not None:
        if hand_over not in HAND_OVERS:
            raise ValueError(f"hand_over must be one of {HAND_OVERS} or None, got {hand_over!r}")
        episode.agent = HandOver(agent, episode.env, pinned=hand_over == "hidden+pinned",
                                 blocked=BLOCKED_BY.get(hand_over))
    rows, positions, masks = [], [], []
    for obs, info, _action in episode:
        tracker = episode.env.unwrapped.world.tracker  # made by the reset
        rows.append((info["rho"], info["theta"], bool(info["target_visible"]), info["goal_rho"]))
        positions.append((tracker.x, tracker.y))
        masks.append(obs["mask"])
    max_steps = int(episode.env.unwrapped.max_steps)
    world = episode.env.unwrapped.world
    cell = world.scene.grid.cell
    straight_way = world.planner.line_is_walkable(cell(tracker.x, tracker.y), cell(world.target.walker.x,
                                                                                   world.target.walker.y))
    episode.close()
    cause, still, hider = None, False, None
    if info["end_reason"] == "lost":
        start = final_unseen_start([r[2] for r in rows])
        cause = loss_cause(rows[start][0], rows[start][1])
        still = held_still(positions, start)
        if cause == "hidden in view":
            hider = hidden_behind(masks[start], rows[start][0], rows[start][1])
    length = len(rows) - 1
    end_theta = rows[-1][1]
    return {"end": info["end_reason"], "length": length, "success": length >= max_steps, "cause": cause,
            "hidden_still": still and cause == "hidden in view", "beyond_still": still and cause == "beyond 7.5 m",
            "faces_hidden": faces_hidden_target(cause, end_theta, straight_way),
            "turned_past": cause is not None and abs(end_theta) > 90.0, "hidden_behind": hider,
            "offsets": [r[0] - r[3] for r in rows if r[2]],
            "handed_over": episode.agent.handed_over / max(length, 1) if hand_over else 0.0}


_worker_agent = None  # each worker process builds the agent once


def _init_worker(spec: str, kwargs: tuple) -> None:
    global _worker_agent
    _worker_agent = build(resolve(spec, kwargs))


def _replay_in_worker(job, hand_over: str | None) -> dict:
    return replay(_worker_agent, job, hand_over)


def replay_all(agent, spec: str, kwargs: tuple, jobs: list, hand_over: str | None, workers: int = 1) -> list[dict]:
    """``replay`` of every job, in the jobs' order: by ``agent`` itself, or in ``workers`` processes (spawned:
    PyBullet is not fork-safe) that each build their own from ``spec`` and ``kwargs``."""
    if workers == 1:
        return [replay(agent, job, hand_over) for job in jobs]
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"), initializer=_init_worker,
                             initargs=(spec, kwargs)) as pool:
        return list(pool.map(_replay_in_worker, jobs, [hand_over] * len(jobs)))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agent", required=True, help="as for python -m uc_evt_bench.run")
    ap.add_argument("--agent-kwargs", default=None, help="as for the runner (JSON)")
    ap.add_argument("--protocol", default="main")
    ap.add_argument("--scenes", default="all")
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--seed", type=int, default=EVALUATION_SEED)
    ap.add_argument("--workers", type=int, default=1, help="processes replaying the episodes")
    ap.add_argument("--out", default=None, help="also write every episode's row to this JSON file (.gz: compressed)")
    ap.add_argument("--hand-over", choices=HAND_OVERS, default=None,
                    help="the planned oracle drives whenever the mask shows no target (hidden), and for 2 s once "
                         "the tracker is pinned (hidden+pinned), or whenever the straight walk is blocked on the map "
                         "(blocked) or in the mask (blocked-in-mask)")
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error(f"--workers must be 1 or more, got {args.workers}")
    try:
        kwargs = parse_kwargs(args.agent_kwargs, "--agent-kwargs")
        jobs = make_jobs(args.protocol, args.scenes, args.episodes, args.seed)
        agent = build(resolve(args.agent, kwargs))  # a bad spec or kwargs are refused here, not in a worker
        if args.out and Path(args.out).is_dir():
            raise Refused(f"--out {args.out} is a folder; expected a JSON file's path, e.g. "
                          f"{Path(args.out) / 'rows.json'}")
    except Refused as e:
        raise SystemExit(f"error: {e}") from None
    by_scene, rows = collections.defaultdict(list), []
    for job, episode in zip(jobs, replay_all(agent, args.agent, kwargs, jobs, args.hand_over, args.workers)):
        by_scene[job.condition.key].append(episode)
        rows.append({"env_id": job.condition.env_id, "condition": job.condition.label, "index": job.index,
                     "episode_seed": job.seed, **{k: episode[k] for k in ROW_KEYS}})
    if args.out:
        write_json(args.out, {"agent": args.agent, "agent_kwargs": dict(kwargs), "protocol": args.protocol,
                              "seed": args.seed, "hand_over": args.hand_over, "episodes": rows}, indent=1)
    over = {None: "", "hidden": ", the planned oracle driving whenever the mask shows no target",
            "hidden+pinned": ", the planned oracle driving whenever the mask shows no target or the tracker is pinned",
            "blocked": ", the planned oracle driving whenever the mask shows no target or it would chase",
            "blocked-in-mask": ", the planned oracle driving whenever the mask shows no target or something on the "
                               "straight walk"}[args.hand_over]
    given = f" {args.agent_kwargs}" if kwargs else ""
    print(f"{args.agent}{given}, {args.protocol}, {args.episodes} episodes per cell from seed {args.seed}{over}")
    counted = ("hidden_still", "beyond_still", "faces_hidden", "turned_past")
    print(f"| cell | SR | {' | '.join(CAUSES)} | hidden, held still | beyond, held still | hidden, facing it, "
          "no straight way | ended > 90° off | " + "".join(f"hidden behind: {h} | " for h in HIDERS)
          + "collision | median rho - rho* when seen [cm] | handed over |")
    print("|---|---|" + "---|" * (len(CAUSES) + len(counted) + len(HIDERS) + 3))
    for key, eps in by_scene.items():
        causes = collections.Counter(e["cause"] for e in eps if e["cause"])
        sr = np.mean([e["success"] for e in eps])  # the runner's SR: the episode reached its horizon
        offsets = np.concatenate([e["offsets"] for e in eps if e["offsets"]] or [[np.nan]])
        print(f"| {key} | {sr:.2f} | " + " | ".join(str(causes[c]) for c in CAUSES)
              + "".join(f" | {sum(e[k] for e in eps)}" for k in counted)
              + "".join(f" | {sum(e['hidden_behind'] == h for e in eps)}" for h in HIDERS)
              + f" | {sum(e['end'] == 'collision' for e in eps)} | {np.median(offsets):+.0f}"
              + f" | {np.mean([e['handed_over'] for e in eps]):.2f} |", flush=True)


if __name__ == "__main__":
    main()
