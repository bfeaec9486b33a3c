"""Write every generated asset (robots, objects, fixtures, textures) under one SDF root."""

from pathlib import Path

from drake_grasp.assets.objects import write_objects
from drake_grasp.assets.robots import write_robots
from drake_grasp.assets.textures import write_textures


def write_all(root: Path) -> list[Path]:
    """Write all assets under ``root`` and return their paths (textures first: objects refer to them)."""
    return [*write_textures(root), *write_robots(root), *write_objects(root)]
