"""Random object poses in a camera's view: the workspace distribution of the pose benchmarks.

* Planar objects (books, registered covers): the cover faces the camera, tilted by an angle uniform in
  [0, max_tilt] about a random in-plane axis, turned uniformly about its normal.
* Tools (screwdriver, wrench): the tool axis x uniformly random on the sphere but at least 30 deg from
  the line of sight (nearer to it the two markers overlap and eq. 1 has nothing to measure), the roll
  about x uniform.

In both cases the object's origin lies at a depth uniform in [near, far] in front of the camera, and
the pose is redrawn until every corner of the object's bounding box projects inside the image with a
margin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_grasp.perception.camera import CameraModel


@dataclass(frozen=True)
class PoseSampling:
    near: float = 0.5
    far: float = 1.2
    max_tilt_deg: float = 60.0
    min_axis_to_ray_deg: float = 30.0
    margin_px: float = 12.0


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _frame_from_x(x: np.ndarray, roll: float) -> np.ndarray:
    helper = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y)
    z = np.cross(x, y)
    R = np.column_stack([x, y, z])
    return R @ RotationMatrix.MakeXRotation(roll).matrix()


def sample_pose(rng: np.random.Generator, camera: CameraModel, half_extents: np.ndarray, planar: bool,
                sampling: PoseSampling = PoseSampling()) -> RigidTransform:
    """A pose X_WO of an object whose bounding box is ``±half_extents`` in O, per the module docstring."""
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half_extents
    for _ in range(1000):
        depth = rng.uniform(sampling.near, sampling.far)
        u = rng.uniform(0.15, 0.85) * camera.width
        v = rng.uniform(0.15, 0.85) * camera.height
        p_CO = camera.deproject_camera([[u, v]], depth)[0]
        if planar:
            # Facing the camera: O's z points back along the line of sight, then tilted and turned.
            towards = -p_CO / np.linalg.norm(p_CO)
            R_face = _frame_from_x(towards, 0.0)[:, [1, 2, 0]]  # columns y, z, x -> z along `towards`
            tilt_axis = rng.uniform(0, 2 * np.pi)
            tilt = np.radians(rng.uniform(0, sampling.max_tilt_deg))
            R_tilt = RotationMatrix.MakeZRotation(tilt_axis) @ RotationMatrix.MakeXRotation(tilt)
            R_CO = R_face @ R_tilt.matrix() @ RotationMatrix.MakeZRotation(rng.uniform(0, 2 * np.pi)).matrix()
        else:
            ray = p_CO / np.linalg.norm(p_CO)
            x = _unit(rng)
            if np.degrees(np.arccos(min(1.0, abs(float(x @ ray))))) < sampling.min_axis_to_ray_deg:
                continue
            R_CO = _frame_from_x(x, rng.uniform(0, 2 * np.pi))
        X_CO = RigidTransform(RotationMatrix(R_CO), p_CO)
        uv, z = camera.project_camera((X_CO.multiply(corners.T)).T)
        m = sampling.margin_px
        if np.all(z > 0.1) and np.all((uv[:, 0] > m) & (uv[:, 0] < camera.width - m)
                                      & (uv[:, 1] > m) & (uv[:, 1] < camera.height - m)):
            return camera.X_WC @ X_CO
    raise RuntimeError("no pose found inside the camera's view; is the object larger than the view?")
