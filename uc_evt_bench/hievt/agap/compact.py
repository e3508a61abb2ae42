"""``python -m uc_evt_bench.hievt.agap.compact IN OUT``: a policy file with its weights stored as float16.

Half the bytes (1.58 → 0.79 MB for the paper's network), which matters because every shipped weights file
stays in the repository's history. The rounded policy is a policy of its own: evaluate the file you ship.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from uc_evt_bench.hievt.agap.policy import load_policy


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0].split(": ", 1)[1])
    ap.add_argument("src", type=Path, help="a policy file or training checkpoint")
    ap.add_argument("dst", type=Path, help="where to write the float16 policy file")
    args = ap.parse_args(argv)
    load_policy(args.src).save(args.dst, torch.float16)
    print(f"{args.dst}: {args.dst.stat().st_size / 1e6:.2f} MB (from {args.src.stat().st_size / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
