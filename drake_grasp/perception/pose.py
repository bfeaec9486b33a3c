"""What every pose estimator returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from pydrake.math import RigidTransform, RollPitchYaw


@dataclass
class PoseEstimate:
    """An object pose X_WO seen by a camera, or ``valid = False`` with the ``reason`` why not.

    ``quality`` is in [0, 1] (method-specific: e.g. the inlier ratio of a homography); ``details`` holds
    what the method measured (pixel detections, inlier counts) for annotation and reports.
    """

    valid: bool
    X_WO: RigidTransform | None = None
    quality: float = 0.0
    reason: str = ""
    details: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def invalid(cls, reason: str, **details: Any) -> PoseEstimate:
        return cls(False, None, 0.0, reason, dict(details))

    def to_json(self) -> dict[str, Any]:
        """``{"valid", "pose": {"xyz", "quaternion_wxyz", "rpy"}}`` as the command line prints it."""
        out: dict[str, Any] = {"valid": self.valid}
        if self.valid and self.X_WO is not None:
            q = self.X_WO.rotation().ToQuaternion()
            out["pose"] = {"xyz": self.X_WO.translation().tolist(), "quaternion_wxyz": [q.w(), q.x(), q.y(), q.z()],
                           "rpy": RollPitchYaw(self.X_WO.rotation()).vector().tolist()}
        else:
            out["reason"] = self.reason
        out["quality"] = round(float(self.quality), 4)
        out["details"] = {k: v for k, v in self.details.items() if _is_json(v)}
        return out


def _is_json(value: Any) -> bool:
    if isinstance(value, (str, int, float, bool)) or value is None:
        return True
    if isinstance(value, (list, tuple)):
        return all(_is_json(v) for v in value)
    return False
