"""The trained-grasp matrix arithmetic (paper sec. V, eqs. 2-5) in Drake's monogram notation.

The paper's ^A T_B (frame B with respect to frame A) is ``X_AB`` here. Frames: B the robot's base (or the
world W), O the object, G the gripper's tool frame with +x along the approach (palm towards the finger
tips) and +y the closing direction. :func:`top_down` is the top-down grasp orientation the table-top pipelines share.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

ROTATION_TOLERANCE = 1e-6
"""Largest |R^T R - I| entry that :func:`from_homogeneous` accepts as a rotation."""


def homogeneous(X: RigidTransform) -> np.ndarray:
    """Eq. 2: the 4x4 matrix [[R, p], [0 0 0 1]] of a pose."""
    return X.GetAsMatrix4()


def from_homogeneous(T: np.ndarray) -> RigidTransform:
    """The pose of a 4x4 homogeneous matrix; ValueError unless it is [[R, p], [0 0 0 1]] with R a rotation."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f"must be 4x4 (got shape {T.shape})")
    if not np.all(np.isfinite(T)):
        raise ValueError("has entries that are not finite")
    if not np.array_equal(T[3], [0.0, 0.0, 0.0, 1.0]):
        raise ValueError(f"bottom row must be [0, 0, 0, 1] (got {T[3].tolist()})")
    R = T[:3, :3]
    deviation = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if deviation > ROTATION_TOLERANCE:
        raise ValueError(f"rotation part is not orthonormal (|R^T R - I| = {deviation:.3g})")
    if np.linalg.det(R) < 0:
        raise ValueError("rotation part is a reflection (det R < 0)")
    return RigidTransform(RotationMatrix(R), T[:3, 3])


def taught_relative_grasp(X_BO: RigidTransform, X_BG: RigidTransform) -> RigidTransform:
    """Eq. 3: the taught grasp X_OG = X_BO^-1 X_BG from the object's and the gripper's poses in B."""
    return X_BO.inverse() @ X_BG


def grasp_pose(X_BO: RigidTransform, X_OG: RigidTransform) -> RigidTransform:
    """Eq. 4: the gripper pose X_BG = X_BO X_OG that grasps the object at X_BO as taught."""
    return X_BO @ X_OG


def rpy_from_matrix(T: np.ndarray) -> tuple[float, float, float]:
    """Eq. 5 on a 4x4 (or its 3x3 rotation block): (gamma, beta, alpha) in radians, with atan2 for atan.

    gamma = atan2(c32, c33), beta = atan2(-c31, sqrt(c32^2 + c33^2)), alpha = atan2(c21, c11). This is
    Drake's ``RollPitchYaw`` (roll, pitch, yaw) = (gamma, beta, alpha), R = Rz(alpha) Ry(beta) Rx(gamma),
    away from pitch = +-90 deg, where roll and yaw are no longer separable and the formula degenerates.
    """
    c = np.asarray(T, dtype=float)[:3, :3]
    gamma = np.arctan2(c[2, 1], c[2, 2])
    beta = np.arctan2(-c[2, 0], np.hypot(c[2, 1], c[2, 2]))
    alpha = np.arctan2(c[1, 0], c[0, 0])
    return float(gamma), float(beta), float(alpha)


def pregrasp_pose(X_WG: RigidTransform, distance: float) -> RigidTransform:
    """The gripper backed off by ``distance`` (m) along its own approach axis: X_WG * translation(-distance, 0, 0)."""
    return X_WG @ RigidTransform([-distance, 0.0, 0.0])


def top_down(yaw: float, closing: Literal["along", "across"]) -> RotationMatrix:
    """R_WG approaching straight down (+x_G = -z_W) and closing (+y_G) horizontally: ``"along"`` world yaw
    ``yaw`` (+y_G = (cos yaw, sin yaw, 0)), or ``"across"`` a horizontal axis at world yaw ``yaw`` (+y_G = (-sin yaw,
    cos yaw, 0), a quarter turn anticlockwise from it)."""
    x = np.array([0.0, 0.0, -1.0])
    if closing == "along":
        y = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    else:
        y = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    return RotationMatrix(np.column_stack([x, y, np.cross(x, y)]))
