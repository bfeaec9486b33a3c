"""What flows from perception through the grasp transform to IK: the plan request and the grasp targets.

A :class:`PlanRequest` is everything the planner's blocks may know when they plan: the detections, the
robot's measured state, the camera's held depth image and its pose as the robot knows it. A pipeline's
:class:`GraspTransform` turns it into :class:`GraspTargets` (X_WG = X_WO X_OG for a taught grasp, eq. 4; a
pose class's or a rectangle's grasp in the other pipelines): per object, the alternatives in the order to try
them, each an arm -> :class:`GraspTarget` map.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from pydrake.math import RigidTransform

from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.detections import Detection
from drake_grasp.perception.obstacles import PerceivedWorld


@dataclass
class PlanRequest:
    """The planner's view of the world when every object has a valid detection."""

    detections: list[Detection]
    q_robot: np.ndarray  # the robot model's measured positions (every joint, fingers included)
    q_posture: np.ndarray  # the measured posture vector (the commanded joints)
    depth: np.ndarray | None  # HxW float32 metres: the held frame the detections came from (NaN: no return)
    camera: CameraModel | None  # intrinsics and the pose the robot believes the held frame was taken from
    time: float
    # Every depth frame of the search, the held one last, each with the camera as the robot believes it took it.
    views: list[tuple[np.ndarray, CameraModel]] = field(default_factory=list)


@dataclass
class GraspTarget:
    """One way to grasp one object with one arm: the tool frame G's grasp pose and its pre-grasp, the opening
    the gripper closes to (0: squeezes with all its force; a little less than the object's width: gently),
    where to put the object down: the tool poses to open at, in the order to try them (none: hold it after
    the lift), and ``withdraw_W``: how the tool moves (m, world frame) after closing, before the lift, to take
    the object out of its holder (None: it lifts straight up)."""

    arm: str
    X_WG: RigidTransform
    X_WG_pregrasp: RigidTransform
    object: str  # the model instance the hand may touch
    info: dict[str, Any] = field(default_factory=dict)
    X_WG_places: tuple[RigidTransform, ...] = ()
    close_width: float = 0.0
    open_width: float | None = None  # m the gripper opens to before the approach (None: as wide as it goes)
    withdraw_W: np.ndarray | None = None


@dataclass
class GraspTargets:
    """Per object, the alternatives to try in order (each an arm -> target map), in the world as believed.

    ``q_plant`` is the plant's positions in that world (the robot as measured, the objects as estimated); IK
    and trajectory optimisation plan at them, against ``world`` when the robot models only itself (obstacles
    seen by its camera; None: the station's own models). ``preferred`` is the arm tried first. With several
    objects each is grasped by its own arm, all at once.
    """

    q_plant: np.ndarray
    objects: list[list[dict[str, GraspTarget]]]
    preferred: str | None = None
    info: dict[str, Any] = field(default_factory=dict)
    world: PerceivedWorld | None = None


@dataclass
class PlanFailure:
    """Why no plan came: ``outcome`` is a trial outcome ("unreachable", "planning_failed", "no_detection",
    ...), ``reason`` says what failed, for the record."""

    outcome: str
    reason: str
    info: dict[str, Any] = field(default_factory=dict)


class GraspTransform(Protocol):
    """A pipeline's grasp-transform block: a plan request and the trial's task (what to grasp, how: e.g.
    the taught grasps) -> grasp targets, or why there are none."""

    def targets(self, request: PlanRequest, task: object) -> GraspTargets | PlanFailure: ...
