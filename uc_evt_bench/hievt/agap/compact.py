"""``python -m uc_evt_bench.hievt.agap.compact IN OUT [--storage int8]``: a policy file with smaller weights.

float16 (the default) halves the bytes (1.58 → 0.79 MB for the paper's network), int8 quarters them (0.40 MB);
this matters because every shipped weights file stays in the repository's history. The rounded policy is a
policy of its own: the command prints how far its actions are from the source's on the source's own seeded
FlexibleRoom episodes, and the file you ship is the one to evaluate.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from uc_evt_bench.hievt.agap.policy import AGAPPolicy, load_policy
from uc_evt_bench.hievt.agap.storage import STORAGES


def action_gap(reference: AGAPPolicy, other: AGAPPolicy, episodes: int = 2, seed: int = 0,
               env_id: str = "UCEVT-FlexibleRoom-v0") -> np.ndarray:
    """|other's action − reference's| (largest of the two commands) on every step of ``episodes`` seeded
    episodes driven by ``reference``, both handed the goal in force as a goal box (``evaluate.run_episode``)."""
    import gymnasium as gym

    import uc_evt_bench  # noqa: F401  (registers the ids)
    from uc_evt_bench.hievt.agap.evaluate import run_episode

    gaps = []

    def reset() -> None:
        reference.reset()
        other.reset()

    def act(mask: np.ndarray, box) -> np.ndarray:
        action = reference.act(mask, box)
        gaps.append(np.abs(other.act(mask, box) - action).max())
        return action

    env = gym.make(env_id)
    try:
        for k in range(episodes):
            run_episode(env, seed + k, reset, act)
    finally:
        env.close()
    return np.array(gaps)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0].split(": ", 1)[1])
    ap.add_argument("src", type=Path, help="a policy file or training checkpoint")
    ap.add_argument("dst", type=Path, help="where to write the smaller policy file")
    ap.add_argument("--storage", choices=[s for s in STORAGES if s != "float32"], default="float16",
                    help="float16 (default) or int8 with a scale per output row (uc_evt_bench.hievt.agap.storage)")
    ap.add_argument("--episodes", type=int, default=2,
                    help="seeded FlexibleRoom episodes (seeds 0, 1, ...) to measure the action gap on; 0: none")
    args = ap.parse_args(argv)
    if args.episodes < 0:
        ap.error(f"--episodes must be 0 or more, got {args.episodes}")
    try:
        source = load_policy(args.src)
    except (OSError, ValueError) as e:
        ap.error(str(e))
    source.save(args.dst, args.storage)
    print(f"{args.dst}: {args.dst.stat().st_size / 1e6:.2f} MB (from {args.src.stat().st_size / 1e6:.2f} MB)")
    if args.episodes:
        gaps = action_gap(source, load_policy(args.dst), args.episodes)
        print(f"action gap to the source over {len(gaps)} steps of {args.episodes} episodes: "
              f"median {np.median(gaps):.2g}, max {gaps.max():.2g}")


if __name__ == "__main__":
    main()
