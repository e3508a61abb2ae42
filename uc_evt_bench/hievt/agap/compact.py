"""``python -m uc_evt_bench.hievt.agap.compact IN OUT [--storage int8]``: a policy file with smaller weights.

float16 (the default) halves the bytes (1.58 → 0.79 MB for the paper's network), int8 quarters them (0.40 MB);
this matters because every shipped weights file stays in the repository's history. The rounded policy is a
policy of its own: evaluate the file you ship.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from uc_evt_bench.hievt.agap.policy import load_policy


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0].split(": ", 1)[1])
    ap.add_argument("src", type=Path, help="a policy file or training checkpoint")
    ap.add_argument("dst", type=Path, help="where to write the smaller policy file")
    ap.add_argument("--storage", choices=("float16", "int8"), default="float16",
                    help="float16 (default) or int8 with a scale per output row (uc_evt_bench.hievt.agap.storage)")
    args = ap.parse_args(argv)
    load_policy(args.src).save(args.dst, args.storage)
    print(f"{args.dst}: {args.dst.stat().st_size / 1e6:.2f} MB (from {args.src.stat().st_size / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
