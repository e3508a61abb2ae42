"""Measure how the mask's target box compares with ``polar_to_bbox`` while the oracle follows the target.

Prints the median ratio of measured to predicted box width and height; the
geometry's PERSON_WIDTH_M is the reference width times the width ratio. Each episode has one target, one of the
18 humanoids, so a few episodes measure a few people: 4 gave width ratios from 1.006 to 1.172 as the draws
changed (session 38), hence 40 by default (about 4 minutes).
Usage: python scripts/calibrate_geometry.py [--episodes 40] [--size 128]
"""

import argparse

import gymnasium as gym
import numpy as np

import uc_evt_bench  # noqa: F401  (registers the envs)
from uc_evt_bench.geometry import PERSON_WIDTH_M, polar_to_bbox
from uc_evt_bench.oracle import StatePIDOracle


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--size", type=int, default=128)
    args = ap.parse_args()
    env = gym.make("UCEVT-FlexibleRoom-v0", obs_size=args.size, distractors=0)
    agent = StatePIDOracle()
    width, height = [], []
    for ep in range(args.episodes):
        obs, info = env.reset(seed=ep)
        agent.reset()
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(agent.act(obs, info))
            done = term or trunc
            box = info["target_bbox"]
            # Only whole, unclipped boxes say something about the person's size.
            if box and box[0] - box[2] / 2 > 0.05 and box[0] + box[2] / 2 < 0.95 and box[1] + box[3] / 2 < 0.99 \
                    and info["rho"] > 150:
                pred = polar_to_bbox(info["rho"], info["theta"])
                width.append(box[2] / pred[2])
                height.append(box[3] / pred[3])
    w, h = float(np.median(width)), float(np.median(height))
    print(f"{len(width)} boxes: width ratio {w:.3f}, height ratio {h:.3f}; "
          f"calibrated PERSON_WIDTH_M = {PERSON_WIDTH_M * w:.3f} m")


if __name__ == "__main__":
    main()
