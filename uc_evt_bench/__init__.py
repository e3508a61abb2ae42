"""uc-evt-bench: User-Centric Embodied Visual Tracking environments, runner and agents.

Importing the package registers every ``UCEVT-<Scene>-v0`` id with gymnasium.
"""

from uc_evt_bench.registry import SCENES, env_ids, register_all

__version__ = "0.1.0"
__all__ = ["SCENES", "env_ids", "register_all", "__version__"]

register_all()
