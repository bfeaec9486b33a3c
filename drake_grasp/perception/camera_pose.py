"""Refining a camera's pose from a plane it knows: the floor a robot stands on, the table an arm works at.

The pose a robot computes for its head camera from its encoders is off by the encoders' offsets and the mount's
calibration (:mod:`drake_grasp.perception.sensing`). A horizontal plane at a known height, seen in the depth
image, tells the camera's height above it and which way is up in the camera frame: that corrects the camera's
tilt and roll (the minimal rotation about the camera's centre that turns the seen plane's normal to +z) and its
height. The heading (a rotation about the vertical) and the horizontal position are not observable from a plane
and are left as they are.

The plane is fitted to depth points whose believed world height lies within ``search`` of the plane's (a sparse
pixel grid), by least squares with the outliers (objects, holders, the robot) dropped in turn. A frame that shows
too little of the plane leaves the pose unchanged (``refined`` false in :func:`refine_camera_pose`'s answer).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.value import AbstractValue, Value
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import Context, LeafSystem
from pydrake.systems.sensors import ImageDepth32F

from drake_grasp.perception.camera import CameraModel, depth_with_gaps


@dataclass(frozen=True)
class ReferencePlane:
    """A horizontal plane z = ``height`` in the world (the floor, a table top) and how to find it."""

    height: float = 0.0  # m
    search: float = 0.06  # m: points believed this close to the plane are candidates
    inlier: float = 0.015  # m: the final fit keeps points this close to it
    stride: int = 6  # px between the sampled pixels
    max_range: float = 3.5  # m: farther returns are too noisy to count
    min_points: int = 400
    max_correction: float = np.radians(2.0)  # rad: a larger tilt correction is not believed


@dataclass
class Refinement:
    X_WC: RigidTransform
    refined: bool
    points: int
    tilt_correction_rad: float = 0.0
    height_correction_m: float = 0.0


def refine_camera_pose(depth: np.ndarray, camera: CameraModel, plane: ReferencePlane) -> Refinement:
    """``camera.X_WC`` corrected by the reference ``plane`` seen in ``depth`` (HxW metres, NaN/0: no return)."""
    rows, cols = np.mgrid[0:camera.height:plane.stride, 0:camera.width:plane.stride]
    z = depth[rows, cols].ravel()
    uv = np.column_stack([cols.ravel(), rows.ravel()]).astype(float)
    good = np.isfinite(z) & (z > 0) & (z < plane.max_range)
    p_C = camera.deproject_camera(uv[good], z[good])
    p_W = (camera.X_WC.multiply(p_C.T)).T
    candidates = np.abs(p_W[:, 2] - plane.height) < plane.search
    if candidates.sum() < plane.min_points:
        return Refinement(camera.X_WC, False, int(candidates.sum()))
    points = p_C[candidates]
    keep = np.ones(len(points), bool)
    for tolerance in (3 * plane.inlier, 2 * plane.inlier, plane.inlier):
        centroid = points[keep].mean(axis=0)
        normal = np.linalg.svd(points[keep] - centroid, full_matrices=False)[2][2]
        keep = np.abs((points - centroid) @ normal) < tolerance
        if keep.sum() < plane.min_points:
            return Refinement(camera.X_WC, False, int(keep.sum()))
    centroid = points[keep].mean(axis=0)
    n_C = np.linalg.svd(points[keep] - centroid, full_matrices=False)[2][2]
    if n_C @ centroid > 0:  # the normal towards the camera (up, for a plane below it)
        n_C = -n_C
    R_WC = camera.X_WC.rotation()
    n_W = R_WC.multiply(n_C)
    axis = np.cross(n_W, [0.0, 0.0, 1.0])
    angle = float(np.arctan2(np.linalg.norm(axis), n_W[2]))
    if angle > plane.max_correction:
        return Refinement(camera.X_WC, False, int(keep.sum()), angle)
    R_fix = RotationMatrix(AngleAxis(angle, axis / np.linalg.norm(axis))) if angle > 1e-12 else RotationMatrix()
    height = float(-(n_C @ centroid))  # the camera's distance from the plane
    p_WC = camera.X_WC.translation().copy()
    correction = plane.height + height - p_WC[2]
    p_WC[2] = plane.height + height
    return Refinement(RigidTransform(R_fix @ R_WC, p_WC), True, int(keep.sum()), angle, float(correction))


class MountedCamera(LeafSystem):
    """``X_WM`` (the body a camera hangs from, as the encoders give it) in; ``X_WC = X_WM X_MC`` out: the camera
    where its calibrated mount ``X_MC`` puts it (``drake-grasp calibrate``'s hand-eye, a camera on a head)."""

    def __init__(self, X_MC: RigidTransform):
        super().__init__()
        self._X_MC = X_MC
        self._X_WM = self.DeclareAbstractInputPort("X_WM", Value(RigidTransform()))
        self.DeclareAbstractOutputPort("X_WC", lambda: AbstractValue.Make(RigidTransform()),
                                       lambda context, output: output.set_value(self._X_WM.Eval(context) @ self._X_MC),
                                       prerequisites_of_calc={self.all_input_ports_ticket()})


class CameraPoseRefinement(LeafSystem):
    """``depth_image`` and ``X_WC`` (the robot's belief) in; ``X_WC`` refined by a reference plane out (cached
    per frame; the belief itself when the frame shows too little of the plane)."""

    def __init__(self, camera: CameraModel, plane: ReferencePlane):
        super().__init__()
        self._camera, self._plane = camera, plane
        self._depth = self.DeclareAbstractInputPort("depth_image", Value(ImageDepth32F(camera.width, camera.height)))
        self._X_WC = self.DeclareAbstractInputPort("X_WC", Value(RigidTransform()))
        # Recomputed when a frame or the belief changes, not at every step.
        self.DeclareAbstractOutputPort("X_WC", lambda: AbstractValue.Make(RigidTransform()), self._calc,
                                       prerequisites_of_calc={self.all_input_ports_ticket()})

    def refinement(self, context: Context) -> Refinement:
        return refine_camera_pose(depth_with_gaps(self._depth.Eval(context).data[:, :, 0]),
                                  self._camera.with_pose(self._X_WC.Eval(context)), self._plane)

    def _calc(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self.refinement(context).X_WC)
