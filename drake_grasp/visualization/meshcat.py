"""Frames drawn in a station's Meshcat: an estimated object frame, a target gripper frame."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Cylinder, Meshcat, MeshcatParams, Rgba
from pydrake.math import RigidTransform, RotationMatrix


def draw_triad(meshcat: Meshcat, path: str, length: float = 0.08, radius: float = 0.003, opacity: float = 1.0
               ) -> None:
    """Frame axes at ``path``: x red, y green, z blue (a cylinder's axis is its z)."""
    z_to_axis = (RotationMatrix.MakeYRotation(np.pi / 2), RotationMatrix.MakeXRotation(-np.pi / 2), RotationMatrix())
    for name, axis, R in zip("xyz", np.eye(3), z_to_axis):
        meshcat.SetObject(f"{path}/{name}", Cylinder(radius, length), Rgba(*axis, opacity))
        meshcat.SetTransform(f"{path}/{name}", RigidTransform(R, axis * length / 2))


LOCALHOST = "localhost"


def new_meshcat(host: str = LOCALHOST) -> Meshcat:
    """A Meshcat server listening on ``host``: this machine only by default ("*": every interface, for a
    browser elsewhere on the network)."""
    return Meshcat(MeshcatParams(host=host))
