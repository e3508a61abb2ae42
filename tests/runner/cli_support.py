"""Helpers of the runner tests: the CLI in a subprocess, pointed at temporary directories, on tiny episodes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SHORT = '{"max_steps": 30}'  # 30-step episodes keep every CLI test under a few seconds

AGENT_FILE = '''
import numpy as np

class Forward:
    """Drives forward slowly and turns towards the white pixels: a third party's 15-line agent."""

    def reset(self, seed=None):
        self.rng = np.random.default_rng(seed)

    def act(self, observation):
        cols = np.flatnonzero((observation["mask"] == 255).all(axis=-1).any(axis=0))
        turn = 0.0 if cols.size == 0 else (cols.mean() / observation["mask"].shape[1] - 0.5) * 2
        return np.array([0.3, turn + 0.01 * self.rng.standard_normal()], dtype=np.float32)
'''


def cli_env(extra_path: Path | None = None, **variables: str) -> dict:
    env = {**os.environ, **variables}
    parts = [str(REPO)] + ([str(extra_path)] if extra_path else []) + [env.get("PYTHONPATH", "")]
    env["PYTHONPATH"] = os.pathsep.join(p for p in parts if p)
    return env


def run_cli(*args: str, cwd: Path, extra_path: Path | None = None, timeout: float = 120,
            **variables: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "uc_evt_bench.run", *args], cwd=cwd,
                          env=cli_env(extra_path, **variables), capture_output=True, text=True, timeout=timeout)


def load(path: Path) -> dict:
    return json.loads(Path(path).read_text())
