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
- ``SR PID @ v``: the state-PID oracle's success rate (episodes that reach 500 steps);
- ``SR planned @ v``: the same for ``uc_evt_bench.planned_oracle.PlannedOracle``, the feasibility oracle: the PID
  in the open, a planned path whenever a straight walk is blocked or the target is hidden (can a tracker keep up
  with the target?).

``hidden %`` is measured with the first oracle of ``--oracle``.
Usage: python scripts/scene_table.py [--env ID ...] [--episodes 20] [--speeds 0.5 1.0 2.0] [--oracle both]
       [--pictures docs/img] [--first-seed 1000]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import uc_evt_bench
from uc_evt_bench.oracle import StatePIDOracle
from uc_evt_bench.pictures import save_picture
from uc_evt_bench.planned_oracle import PIDUnlessHidden, PlannedOracle
from uc_evt_bench.world.terrain import elevation_levels

FIRST_SEED = 1000


def layout_stats(env) -> dict:
    """Elevation levels and obstacle cover of the env's current layout (after a reset)."""
    world = env.unwrapped.world
    grid = world.scene.grid
    return {"levels": elevation_levels(grid.height_m, world.planner.free),
            "cover": float(grid.blocked[1:-1, 1:-1].mean())}


def oracle_run(env_id: str, speed: float, episodes: int, oracle: str = "pid", first_seed: int = FIRST_SEED,
               **env_kwargs) -> dict:
    """SR, AR, end reasons and hidden-step share of an oracle over seeded episodes.

    ``oracle``: ``"pid"`` (the state PID), ``"planned"`` (``PlannedOracle``) or ``"pid-planned"``
    (``PIDUnlessHidden``, the teacher of ``data.collect --expert pid-planned``, towards the env's own goals);
    ``env_kwargs`` go to the env.
    """
    env = gym.make(env_id, target_speed_mps=speed, **env_kwargs)
    agent = {"pid": StatePIDOracle, "planned": lambda: PlannedOracle(env),
             "pid-planned": lambda: PIDUnlessHidden(env)}[oracle]()
    hidden, steps, failed, returns, reasons = 0, 0, [], [], {}
    for k in range(episodes):
        obs, info = env.reset(seed=first_seed + k)
        agent.reset(first_seed + k)
        done, total = False, 0.0
        while not done:
            obs, r, term, trunc, info = env.step(agent.act(obs, info))
            total += r
            hidden += not info["target_visible"]
            steps += 1
            done = term or trunc
        returns.append(total)
        reasons[info["end_reason"]] = reasons.get(info["end_reason"], 0) + 1
        if info["end_reason"] != "max_steps":
            failed.append((first_seed + k, info["step"], info["end_reason"]))
    stats = layout_stats(env)
    env.close()
    return {"SR": reasons.get("max_steps", 0) / episodes, "AR": float(np.mean(returns)), "reasons": reasons,
            "hidden": hidden / steps, "failed": failed, **stats}


def picture(env_id: str, out: Path) -> Path:
    """The env's picture (first-person RGB, mask, top-down map) after a seeded reset and 30 oracle steps."""
    env = gym.make(env_id, render_mode="rgb_array", target_speed_mps=1.0)
    agent = StatePIDOracle()
    obs, info = env.reset(seed=FIRST_SEED)
    for _ in range(30):
        obs, _r, term, trunc, info = env.step(agent.act(obs, info))
        if term or trunc:
            break
    path = out / f"{gym.spec(env_id).kwargs['scene']}.png"  # the scene file's stem
    save_picture(path, env.render())  # a palette PNG when the render has at most 256 colours (uc_evt_bench.pictures)
    env.close()
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", nargs="+", default=uc_evt_bench.env_ids())
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.5, 1.0, 2.0])
    ap.add_argument("--oracle", choices=["pid", "planned", "both"], default="both")
    ap.add_argument("--pictures", type=Path, default=None, help="folder to write one PNG per scene into")
    ap.add_argument("--first-seed", type=int, default=FIRST_SEED, help="seeds first-seed, first-seed + 1, ...")
    args = ap.parse_args()
    speeds = sorted(set(args.speeds) | {1.0})
    kinds = {"pid": ["pid"], "planned": ["planned"], "both": ["pid", "planned"]}[args.oracle]
    label = {"pid": "PID", "planned": "planned"}
    cols = [(oracle, v) for oracle in kinds for v in speeds]
    print(f"oracle episodes per figure: {args.episodes}, seeds {args.first_seed}–{args.first_seed + args.episodes - 1}")
    print("| scene | hidden % | levels | cover % | "
          + " | ".join(f"SR {label[o]} @ {v:.1f}" for o, v in cols) + " |")
    print("|---|---:|---:|---:|" + "---:|" * len(cols))
    for env_id in args.env:
        runs = {(o, v): oracle_run(env_id, v, args.episodes, oracle=o, first_seed=args.first_seed)
                for o, v in cols}
        base = runs[(kinds[0], 1.0)]
        srs = " | ".join(f"{runs[c]['SR']:.2f}" for c in cols)
        print(f"| {env_id} | {100 * base['hidden']:.1f} | {base['levels']} | {100 * base['cover']:.1f} | {srs} |",
              flush=True)
        for (o, v), r in runs.items():
            if r["failed"]:
                print(f"<!-- {env_id} {label[o]} at {v} m/s failed (seed, step, reason): "
                      f"{r['failed']} -->", flush=True)
        if args.pictures:
            args.pictures.mkdir(parents=True, exist_ok=True)
            picture(env_id, args.pictures)


if __name__ == "__main__":
    main()
