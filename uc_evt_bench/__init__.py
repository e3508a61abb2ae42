"""uc-evt-bench: User-Centric Embodied Visual Tracking environments, runner and agents.

Importing the package registers every ``UCEVT-<Scene>-v0`` id with gymnasium, and holds MKL (torch's CPU
matrix products) to its COMPATIBLE branch unless ``MKL_CBWR`` is already set: then a torch agent rounds the
same on every x86 CPU and its runs replay exactly anywhere (docs/leaderboard.md). MKL reads the variable at
its first call, so this must come before torch computes; ``MKL_CBWR=AUTO`` restores MKL's choice by CPU.
"""

import os

os.environ.setdefault("MKL_CBWR", "COMPATIBLE")

from uc_evt_bench.registry import SCENES, env_ids, register_all

__version__ = "0.1.0"
__all__ = ["SCENES", "env_ids", "register_all", "__version__"]

register_all()
