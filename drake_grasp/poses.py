"""Pose arithmetic shared by perception scoring, grasp scoring, the pipelines and tests."""

from __future__ import annotations

import operator
from functools import reduce

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_grasp.catalogue import RESTS, Symmetry

_TURNS = {"x": RotationMatrix.MakeXRotation, "y": RotationMatrix.MakeYRotation, "z": RotationMatrix.MakeZRotation}


def rest_rotation(name: str) -> RotationMatrix:
    """R_SO of catalogued object ``name`` lying on a horizontal surface S at yaw 0 (its ``catalogue.Rest``)."""
    turns = [_TURNS[axis](np.radians(degrees)) for axis, degrees in RESTS[name].turns]
    return reduce(operator.matmul, turns) if turns else RotationMatrix()


def angle_between(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (rad) between two directions."""
    cos = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.arccos(np.clip(cos, -1.0, 1.0)))


def pose_error(X_A: RigidTransform, X_B: RigidTransform, symmetry: Symmetry = "none") -> tuple[float, float]:
    """Translation distance (m) and rotation angle (rad) between two poses of the same object.

    An object's symmetry makes some poses the same pose: ``"x_axis"`` (a screwdriver: any roll about x)
    compares only the x axes; ``"x_half_turn"`` (a flat wrench: a half turn about x) takes the nearer of
    the two equivalent rotations.
    """
    translation = float(np.linalg.norm(X_A.translation() - X_B.translation()))
    if symmetry == "x_axis":
        return translation, angle_between(X_A.rotation().col(0), X_B.rotation().col(0))
    R_AB = X_A.rotation().inverse() @ X_B.rotation()
    angle = float(R_AB.ToAngleAxis().angle())
    if symmetry == "x_half_turn":
        flipped = R_AB @ RotationMatrix.MakeXRotation(np.pi)
        angle = min(angle, float(flipped.ToAngleAxis().angle()))
    return translation, angle
