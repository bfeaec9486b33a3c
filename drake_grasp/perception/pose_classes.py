"""Pose-class's 44 object-pose classes (Yu et al.; shared/DATA.md) and the grasp yaw of a class's centre.

Classes are numbered object by object in :data:`~drake_grasp.catalogue.POSE_CLASS_OBJECTS`' order: an object's
lying classes k = 0 .. n-1 cover yaw [30 k, 30 (k+1)) deg on the table, folded by its period (a box turned by
180 deg is the same box), then its upright class if it has one. The yaw is the object frame's x axis from the
world's x axis, about the table's normal. A class's centre (30 k + 15 deg) is where the gripper's yaw comes from.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from drake_grasp.catalogue import OBJECTS, POSE_CLASS_OBJECTS

CLASS_SPAN_DEG = 30.0


@dataclass(frozen=True)
class PoseClass:
    index: int
    object: str
    upright: bool
    yaw_centre_deg: float | None  # None for an upright class (any yaw)


@cache
def pose_classes() -> tuple[PoseClass, ...]:
    """All the classes, by index."""
    classes: list[PoseClass] = []
    for name in POSE_CLASS_OBJECTS:
        spec = OBJECTS[name].pose_classes
        classes += [PoseClass(len(classes) + k, name, False, CLASS_SPAN_DEG * (k + 0.5)) for k in range(spec.lying)]
        if spec.upright:
            classes.append(PoseClass(len(classes), name, True, None))
    return tuple(classes)


def pose_class(object_name: str, yaw_deg: float, upright: bool = False) -> PoseClass:
    """The class of ``object_name`` lying at ``yaw_deg`` (or standing, ``upright``)."""
    if object_name not in POSE_CLASS_OBJECTS:
        raise KeyError(f"'{object_name}' has no pose classes (objects: {', '.join(POSE_CLASS_OBJECTS)})")
    spec = OBJECTS[object_name].pose_classes
    own = [c for c in pose_classes() if c.object == object_name]
    if upright:
        if not spec.upright:
            raise ValueError(f"a {object_name} has no upright class")
        return own[-1]
    if not np.isfinite(yaw_deg):
        raise ValueError(f"yaw must be finite (got {yaw_deg})")
    k = int(np.floor((yaw_deg % spec.period_deg) / CLASS_SPAN_DEG)) % spec.lying
    return own[k]


def class_centre_yaw(index: int) -> float | None:
    """The yaw (rad) at the centre of class ``index``, None for an upright class."""
    c = pose_classes()[index]
    return None if c.yaw_centre_deg is None else float(np.radians(c.yaw_centre_deg))


def yaw_error_deg(object_name: str, yaw_a_deg: float, yaw_b_deg: float) -> float:
    """The smallest yaw difference of two poses of an object lying down, modulo its period."""
    period = OBJECTS[object_name].pose_classes.period_deg
    d = (yaw_a_deg - yaw_b_deg) % period
    return float(min(d, period - d))
