"""Python in a fresh interpreter under chosen MKL settings: MKL reads them once, at its first call, so a test
process whose MKL has started cannot stand in for one started under other settings."""

import os
import subprocess
import sys


def run(args: list[str], timeout_s: float = 120, **env) -> subprocess.CompletedProcess:
    """``python ARGS`` with this process's environment less every ``MKL_`` variable, plus ``env``."""
    full = {k: v for k, v in os.environ.items() if not k.startswith("MKL_")}
    return subprocess.run([sys.executable, *args], env={**full, **env}, capture_output=True, text=True,
                          timeout=timeout_s)


def last_line(args: list[str], **env) -> str:
    """The last line ``run(args, **env)`` printed; it must exit 0."""
    done = run(args, **env)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout.strip().splitlines()[-1]
