"""``python -m uc_evt_bench.video``: replay chosen episodes of a protocol as MP4/GIF videos and per-step traces.

Each episode is played exactly as the runner plays it (``run_episode`` with
the episode's seed), through a wrapper that logs every step; the record that
comes out is checked against ``--results`` when given. A frame is the env's
picture (``render_mode="rgb_array"``): first-person RGB, the mask with the
goal box (red) and the target box (yellow), the top-down map, and the
instruction in force as a caption. MP4 through OpenCV, GIF through Pillow.

    python -m uc_evt_bench.video --agent bbox-pid --scenes FlexibleRoom --episodes 0,1 --out videos/
    python -m uc_evt_bench.video --agent bbox-pid --episodes 0-4 --no-mp4 --trace leaderboard/bbox-pid/traces.json.gz
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Callable

import cv2
import gymnasium as gym
import numpy as np

import uc_evt_bench  # noqa: F401  (registers the envs)
from uc_evt_bench.agents.protocol import observes_rgb
from uc_evt_bench.envs.tracking_env import DT_S
from uc_evt_bench.jsonfile import write_json
from uc_evt_bench.leaderboard.traces import TRACE_VERSION
from uc_evt_bench.refusals import Refused, refuse_a_file_for_a_folder, report_refused
from uc_evt_bench.registry import MAX_EPISODE_STEPS
from uc_evt_bench.runner.episode import Clock, check_env_arguments, make_env, run_episode
from uc_evt_bench.runner.loading import build, resolve
from uc_evt_bench.runner.protocols import (EVALUATION_SEED, PROTOCOLS, EpisodeJob, make_jobs, parse_env_kwargs,
                                           parse_kwargs)
from uc_evt_bench.runner.results import read_results, record_id

FPS = round(1 / DT_S)  # one video frame per env step: real time


class StepLog(gym.Wrapper):
    """Logs the goal and the target's box at reset and every step, and hands each picture to ``on_frame``."""

    def __init__(self, env: gym.Env, on_frame: Callable[[int, np.ndarray], None] | None = None):
        super().__init__(env)
        self.on_frame = on_frame
        self.goal_rho, self.goal_theta, self.target_box = [], [], []

    def reset(self, **kwargs):
        self.goal_rho, self.goal_theta, self.target_box = [], [], []
        obs, info = self.env.reset(**kwargs)
        self._log(info)
        return obs, info

    def step(self, action):
        out = self.env.step(action)
        self._log(out[-1])
        return out

    def _log(self, info: dict) -> None:
        self.goal_rho.append(float(info["goal_rho"]))
        self.goal_theta.append(float(info["goal_theta"]))
        box = info["target_bbox"]
        self.target_box.append(None if box is None else [float(v) for v in box])
        if self.on_frame is not None:
            self.on_frame(info["step"], self.env.render())


def trace_of(protocol: str, record: dict, log: StepLog) -> dict:
    """The traces-file entry of one replayed episode (see :mod:`uc_evt_bench.leaderboard.traces`)."""
    return {"protocol": protocol, "env_id": record["env_id"], "condition": record["condition"],
            "seed": record["seed"], "length": record["length"], "return": record["return"],
            "image_size": int(log.unwrapped.obs_size), "switch_steps": [int(row[0]) for row in record["schedule"][1:]],
            "goal_rho": log.goal_rho, "goal_theta": log.goal_theta, "target_box": log.target_box}


class Mp4Writer:
    """Frames (RGB) to an MP4 file as they come, so a 500-step episode never sits in memory."""

    def __init__(self, path: Path, fps: int = FPS):
        self.path, self.fps, self.writer = Path(path), fps, None

    def __call__(self, step: int, frame: np.ndarray) -> None:
        if self.writer is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            h, w = frame.shape[:2]
            self.writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (w, h))
            if not self.writer.isOpened():
                raise RuntimeError(f"OpenCV cannot write MP4 to {self.path}")
        self.writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))

    def close(self) -> None:
        if self.writer is not None:
            self.writer.release()


class GifFrames:
    """The frames of steps ``first..last`` (inclusive), scaled, kept to be written as one GIF."""

    def __init__(self, first: int = 0, last: int = MAX_EPISODE_STEPS, scale: float = 0.5):
        self.first, self.last, self.scale, self.frames = first, last, scale, []

    def __call__(self, step: int, frame: np.ndarray) -> None:
        if self.first <= step <= self.last:
            h, w = frame.shape[:2]
            self.frames.append(cv2.resize(frame, (round(w * self.scale), round(h * self.scale)),
                                          interpolation=cv2.INTER_AREA))

    def save(self, path: Path, fps: int = FPS) -> None:
        from PIL import Image

        Path(path).parent.mkdir(parents=True, exist_ok=True)
        images = [Image.fromarray(f) for f in self.frames]
        images[0].save(path, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0,
                       optimize=True)


def record_episode(agent, agent_name: str, job: EpisodeJob, protocol: str, sinks: list[Callable],
                   clock: Clock = Clock()):
    """Play one job as the runner would, sending each picture to every sink; returns (record, trace entry)."""
    env = make_env(job, rgb=observes_rgb(agent), render_mode="rgb_array" if sinks else None)
    log = StepLog(env, (lambda step, frame: [sink(step, frame) for sink in sinks]) if sinks else None)
    try:
        record = run_episode(agent, agent_name, log, job, clock)
    finally:
        env.close()
    return record, trace_of(protocol, record, log)


def parse_indices(text: str) -> list[int]:
    """``"0,3,5-7"`` -> [0, 3, 5, 6, 7]."""
    out = []
    for part in text.split(","):
        lo, _, hi = part.strip().partition("-")
        try:
            first, last = int(lo), int(hi or lo)
        except ValueError:
            first, last = -1, -1
        if not 0 <= first <= last:
            raise Refused(f"--episodes must be indices >= 0 and ranges FIRST-LAST, e.g. '0,3,5-7'; got {text!r}")
        out += list(range(first, last + 1))
    return sorted(set(out))


def parse_steps(text: str | None) -> list[int]:
    """``--gif-steps "100:180"`` -> [100, 180]; None: the whole episode."""
    if text is None:
        return [0, MAX_EPISODE_STEPS]
    first, _, last = text.partition(":")
    try:
        steps = [int(first), int(last)]
    except ValueError:
        steps = [-1, -1]
    if not 0 <= steps[0] <= steps[1]:
        raise Refused(f"--gif-steps must be FIRST:LAST with 0 <= FIRST <= LAST, e.g. '100:180'; got {text!r}")
    return steps


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m uc_evt_bench.video", description=__doc__.splitlines()[0])
    p.add_argument("--agent", required=True, help="as for python -m uc_evt_bench.run")
    p.add_argument("--agent-kwargs", default=None, help="as for the runner (JSON)")
    p.add_argument("--protocol", default="main", choices=list(PROTOCOLS))
    p.add_argument("--scenes", default="FlexibleRoom", help="comma list of env ids or scene names, or 'all'")
    p.add_argument("--condition", default=None, help="only this condition label (e.g. speed=2.0); default: all")
    p.add_argument("--episodes", default="0", help="episode indices within each condition: '0,3,5-7'")
    p.add_argument("--seed", type=int, default=EVALUATION_SEED)
    p.add_argument("--env-kwargs", default=None, help="as for the runner (JSON)")
    p.add_argument("--latency", type=float, default=None, help="as for the runner: a fixed compute time per decision")
    p.add_argument("--out", type=Path, default=Path("videos"), help="folder for the videos")
    p.add_argument("--no-mp4", action="store_true", help="no MP4")
    p.add_argument("--gif", action="store_true", help="also write a GIF (Pillow)")
    p.add_argument("--gif-steps", default=None, metavar="FIRST:LAST", help="only these steps in the GIF")
    p.add_argument("--gif-scale", type=float, default=0.5)
    p.add_argument("--trace", type=Path, default=None, help="write the per-step traces (goal-switch plot) here")
    p.add_argument("--results", type=Path, default=None, help="a results file the replays must agree with")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        wanted, gif_range = parse_indices(args.episodes), parse_steps(args.gif_steps)
        jobs = [j for j in make_jobs(args.protocol, args.scenes, max(wanted) + 1, args.seed,
                                     parse_env_kwargs(args.env_kwargs))
                if j.index in wanted and args.condition in (None, j.condition.label)]
        if not jobs:
            raise Refused(f"no episode matches --condition {args.condition!r}")
        check_env_arguments(jobs)
        clock = Clock(latency_s=args.latency)
        if args.gif or not args.no_mp4:
            refuse_a_file_for_a_folder(args.out, "a folder for the videos", f"--out {args.out}")
        spec = resolve(args.agent, parse_kwargs(args.agent_kwargs, "--agent-kwargs"))
        agent = build(spec)
        stored = {}
        if args.results:
            try:
                stored = {record_id(r): r for r in read_results(args.results)["episodes"]}
            except Refused as e:
                raise Refused(f"--results {e}") from None
    except Refused as e:  # bad input: what was expected; any other error keeps its traceback
        return report_refused(e)
    traces, failed = [], 0
    for job in jobs:
        stem = f"{job.condition.env_id}_{job.condition.label}_seed{job.seed}".replace("=", "")
        mp4 = None if args.no_mp4 else Mp4Writer(args.out / f"{stem}.mp4")
        gif = GifFrames(*gif_range, scale=args.gif_scale) if args.gif else None
        try:
            record, trace = record_episode(agent, spec.spec, job, args.protocol, [s for s in (mp4, gif) if s],
                                           clock)
        finally:
            if mp4:
                mp4.close()
        if gif:
            gif.save(args.out / f"{stem}.gif")
        traces.append(trace)
        old = stored.get(job.id)
        same = old is None or (old["length"], old["return"]) == (record["length"], record["return"])
        failed += not same
        print(f"{stem}: length {record['length']}, return {record['return']:.2f}, {record['end_reason']}"
              + ("" if old is None else "  (matches the results file)" if same else
                 f"  DIFFERS from the results file: {old['length']}, {old['return']:.2f}"), file=sys.stderr)
    if args.trace:
        doc = {"trace_version": TRACE_VERSION, "agent": spec.spec, "episodes": traces}
        if spec.kwargs:  # only when given, as in the results file's agent block
            doc["agent_kwargs"] = dict(spec.kwargs)
        write_json(args.trace, doc, separators=(",", ":"))  # gzip-compressed when the name ends in .gz
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
