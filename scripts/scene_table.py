"""What makes each scene hard: occlusion under the oracle, elevation levels, obstacle cover, and oracle SR per speed.

For every registered scene (or ``--env``) this runs the privileged state-PID
oracle (``uc_evt_bench.oracle.StatePIDOracle``) for ``--episodes`` episodes
per target speed, seeds 1000, 1001, ... (so every row can be replayed), and
prints a Markdown table:

- ``hidden %``: share of steps at 1.0 m/s with the target occluded or out of
  view (``info["target_visible"]`` false: no target pixel, |theta| > 45° or
  rho > 750 cm);
- ``levels``: distinct ground heights holding ≥ 2 % of the walkable cells;
- ``cover %``: share of the scene's area that is blocked (obstacles, walls,
  cliff bands);
- ``SR @ v``: the oracle's success rate (episodes that reach 500 steps).

Usage: python scripts/scene_table.py [--env ID ...] [--episodes 20] [--speeds 0.5 1.0 2.0] [--pictures docs/img]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import uc_evt_bench
from uc_evt_bench.oracle import StatePIDOracle
from uc_evt_bench.world.terrain import elevation_levels

FIRST_SEED = 1000


def layout_stats(env) -> dict:
    """Elevation levels and obstacle cover of the env's current layout (after a reset)."""
    world = env.unwrapped.world
    grid = world.scene.grid
    return {"levels": elevation_levels(grid.height_m, world.planner.free), "cover": float(grid.blocked[1:-1, 1:-1].mean())}


def oracle_run(env_id: str, speed: float, episodes: int) -> dict:
    """SR and hidden-step share of the oracle over ``episodes`` seeded episodes at target speed ``speed``."""
    env = gym.make(env_id, target_speed_mps=speed)
    agent = StatePIDOracle()
    success, hidden, steps, failed = 0, 0, 0, []
    for k in range(episodes):
        obs, info = env.reset(seed=FIRST_SEED + k)
        agent.reset(FIRST_SEED + k)
        done = False
        while not done:
            obs, _r, term, trunc, info = env.step(agent.act(obs, info))
            hidden += not info["target_visible"]
            steps += 1
            done = term or trunc
        success += info["end_reason"] == "max_steps"
        if info["end_reason"] != "max_steps":
            failed.append((FIRST_SEED + k, info["step"], info["end_reason"]))
    stats = layout_stats(env)
    env.close()
    return {"SR": success / episodes, "hidden": hidden / steps, "failed": failed, **stats}


def picture(env_id: str, out: Path) -> Path:
    """The env's picture (first-person RGB, mask, top-down map) after a seeded reset and 30 oracle steps."""
    import cv2

    env = gym.make(env_id, render_mode="rgb_array", target_speed_mps=1.0)
    agent = StatePIDOracle()
    obs, info = env.reset(seed=FIRST_SEED)
    for _ in range(30):
        obs, _r, term, trunc, info = env.step(agent.act(obs, info))
        if term or trunc:
            break
    path = out / f"{env_id.split('-')[1].lower()}.png"
    cv2.imwrite(str(path), cv2.cvtColor(env.render(), cv2.COLOR_RGB2BGR))
    env.close()
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", nargs="+", default=uc_evt_bench.env_ids())
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.5, 1.0, 2.0])
    ap.add_argument("--pictures", type=Path, default=None, help="folder to write one PNG per scene into")
    args = ap.parse_args()
    speeds = sorted(set(args.speeds) | {1.0})
    print(f"oracle episodes per figure: {args.episodes}, seeds {FIRST_SEED}–{FIRST_SEED + args.episodes - 1}")
    print("| scene | hidden % | levels | cover % | " + " | ".join(f"SR @ {v:.1f} m/s" for v in speeds) + " |")
    print("|---|---:|---:|---:|" + "---:|" * len(speeds))
    for env_id in args.env:
        runs = {v: oracle_run(env_id, v, args.episodes) for v in speeds}
        base = runs[1.0]
        srs = " | ".join(f"{runs[v]['SR']:.2f}" for v in speeds)
        print(f"| {env_id} | {100 * base['hidden']:.1f} | {base['levels']} | {100 * base['cover']:.1f} | {srs} |",
              flush=True)
        for v in speeds:
            if runs[v]["failed"]:
                print(f"<!-- {env_id} at {v} m/s failed (seed, step, reason): {runs[v]['failed']} -->", flush=True)
        if args.pictures:
            args.pictures.mkdir(parents=True, exist_ok=True)
            picture(env_id, args.pictures)


if __name__ == "__main__":
    main()
