"""The repository's size as a fresh clone has it: history and checkout, against the 50 MB limit.

Clones the committed HEAD of the repository this script sits in (``git clone --no-local``, so the history is
packed as a fetch would pack it), repacks it with ``git gc --aggressive``, and counts bytes as ``du -sb`` does
(files and folders): the ``.git`` folder (the history) and the rest (the checkout). Uncommitted changes are not
counted.
Usage: python scripts/repo_size.py [--largest 10]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import tempfile
from pathlib import Path

LIMIT_MB = 50.0  # the scenes issue: "the whole repository stays under 50 MB"
ROOT = Path(__file__).resolve().parents[1]


def tree_bytes(folder: Path, skip: str | None = None) -> int:
    """``du -sb folder``: the apparent bytes of every file and folder under it (each hard link once), leaving out
    the top-level ``skip``."""
    seen, total = set(), 0
    for dirpath, dirnames, filenames in os.walk(folder):
        if skip is not None and Path(dirpath) == folder and skip in dirnames:
            dirnames.remove(skip)
        for name in [*filenames, *dirnames] + (["."] if Path(dirpath) == folder else []):
            st = os.lstat(os.path.join(dirpath, name))
            if (st.st_dev, st.st_ino) not in seen:
                seen.add((st.st_dev, st.st_ino))
                total += st.st_size
    return total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--largest", type=int, default=10, help="list this many of the largest checked-out files")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        clone = Path(tmp) / "clone"
        subprocess.run(["git", "clone", "-q", "--no-local", ROOT.as_uri(), str(clone)], check=True)
        subprocess.run(["git", "-C", str(clone), "gc", "-q", "--aggressive"], check=True)
        history, checkout = tree_bytes(clone / ".git"), tree_bytes(clone, skip=".git")
        head = subprocess.run(["git", "-C", str(clone), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
        files = subprocess.run(["git", "-C", str(clone), "ls-files", "-z"], capture_output=True, text=True,
                               check=True).stdout.split("\0")
        sizes = sorted(((clone / f).stat().st_size, f) for f in files if f)
    total = history + checkout
    print(f"{head}: {total / 1e6:.2f} MB = {history / 1e6:.2f} MB of history + {checkout / 1e6:.2f} MB checked out; "
          f"{LIMIT_MB - total / 1e6:.2f} MB left under {LIMIT_MB:.0f} MB")
    for size, name in reversed(sizes[-args.largest:] if args.largest else []):
        print(f"  {size / 1e6:6.2f} MB  {name}")


if __name__ == "__main__":
    main()
