"""Where the shipped data lives: the top-level ``envs_assets`` folder, installed as a package."""

from importlib.resources import files
from pathlib import Path

ASSETS = Path(str(files("envs_assets")))
