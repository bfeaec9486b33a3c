"""Where the package's data lives, in a checkout and in an installed wheel alike.

A wheel carries ``sdf/`` and ``models/`` inside the package (``drake_grasp/sdf``); a checkout keeps them
at the repository root beside ``drake_grasp/``.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


def _data_dir(name: str) -> Path:
    for candidate in (PACKAGE_DIR / name, PACKAGE_DIR.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"drake_grasp data folder '{name}' not found beside {PACKAGE_DIR}")


@cache
def sdf_root() -> Path:
    """The folder holding ``package.xml`` (``package://drake_grasp/...``)."""
    return _data_dir("sdf")


@cache
def models_root() -> Path:
    """Trained weights and taught grasps."""
    return _data_dir("models")


def scenarios_dir() -> Path:
    """The shipped scenario YAML files."""
    return PACKAGE_DIR / "scenarios" / "data"
