"""Pose arithmetic shared by perception scoring, grasp scoring and tests."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform


def pose_error(X_A: RigidTransform, X_B: RigidTransform) -> tuple[float, float]:
    """Translation distance (m) and rotation angle (rad) between two poses of the same frame."""
    translation = float(np.linalg.norm(X_A.translation() - X_B.translation()))
    R_AB = X_A.rotation().inverse() @ X_B.rotation()
    return translation, float(R_AB.ToAngleAxis().angle())
