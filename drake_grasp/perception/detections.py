"""What perception hands a planner: one :class:`Detection` base for every pipeline's perception.

* :class:`PoseEstimate`: an object's 6-D pose X_WO (trained-grasp's colour markers and homography);
* :class:`PoseClassDetection`: one object's pose class, its image centroid and position on the table, and
  :class:`SceneDetection`: every object a frame shows (pose-class);
* :class:`RectangleDetection`: grasp rectangles in the image (grasp-rectangle).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw


@dataclass
class Detection:
    """Something a camera saw, or ``valid = False`` with the ``reason`` why not.

    ``quality`` is in [0, 1] (method-specific: e.g. the inlier ratio of a homography); ``details`` holds
    what the method measured (pixel detections, inlier counts, ``latency_s``) for annotation and reports.
    """

    valid: bool
    quality: float = 0.0
    reason: str = ""
    details: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def invalid(cls, reason: str, **details: Any) -> Detection:
        return cls(valid=False, reason=reason, details=dict(details))


@dataclass
class PoseEstimate(Detection):
    """An object pose X_WO (None unless valid)."""

    X_WO: RigidTransform | None = None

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


@dataclass
class PoseClassDetection(Detection):
    """An object's pose class (index into the pipeline's class list, e.g. 44 classes; ``quality`` its
    probability), the world yaw of the class centre (rad; 0 for an upright class), the object's centroid in
    the image (pixels, OpenCV's convention) and where its ray meets the plane of the object's centre (p_WO)."""

    object: str = ""
    pose_class: int = -1
    upright: bool = False
    yaw: float = 0.0
    centroid_uv: tuple[float, float] = (0.0, 0.0)
    p_WO: np.ndarray | None = None


@dataclass
class SceneDetection(Detection):
    """Every object one frame shows (pose-class's segments, largest first), each a :class:`PoseClassDetection`."""

    objects: list[PoseClassDetection] = field(default_factory=list)

    def of(self, object_name: str) -> PoseClassDetection | None:
        """The largest valid segment classified as ``object_name`` (None: none was). The pose classifier names
        each object at most once (``pose_classifier.label_segments``): a segment whose object another segment is
        is invalid."""
        return next((o for o in self.objects if o.valid and o.object == object_name), None)


@dataclass
class RectangleDetection(Detection):
    """Grasp rectangles in the image, best first (:class:`drake_grasp.perception.rectangles.GraspRectangle`)."""

    rectangles: list[Any] = field(default_factory=list)


def _is_json(value: Any) -> bool:
    if isinstance(value, (str, int, float, bool)) or value is None:
        return True
    if isinstance(value, (list, tuple)):
        return all(_is_json(v) for v in value)
    return False
