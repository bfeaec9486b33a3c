"""The pinhole camera model every pipeline shares: intrinsics K, extrinsics X_WC, projection, deprojection.

Camera frame C follows Drake (and OpenCV): +z along the optical axis, +x right, +y down in the image.
Pixel coordinates follow OpenCV: the centre of the pixel in column c and row r is at (u, v) = (c, r).
Drake's ``CameraInfo`` measures from the image's top-left corner instead (pixel centres at c + 0.5, r +
0.5; measured here: a rendered tilted plane's depth matches the pinhole model to 0.1 um there and is
0.6 mm off at (c, r)), so :meth:`CameraModel.from_camera_info` subtracts half a pixel from its principal
point: Drake's default (W/2 - 0.5, H/2 - 0.5) becomes (W/2 - 1, H/2 - 1).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.sensors import CameraInfo

from drake_grasp.errors import UserError, read_yaml

MAX_IMAGE_SIDE = 100_000  # px: a camera file asking for more is a mistake, not a camera


@dataclass(frozen=True)
class CameraModel:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    skew: float = 0.0
    X_WC: RigidTransform = field(default_factory=RigidTransform)
    # A camera a robot's joints move (the PR2's head): the body it hangs from ("model::body") and its pose
    # there, as calibrated; X_WC is then the pose it was calibrated at.
    mount_frame: str | None = None
    X_MC: RigidTransform | None = None

    @classmethod
    def from_camera_info(cls, info: CameraInfo, X_WC: RigidTransform | None = None) -> CameraModel:
        """From Drake's intrinsics (principal point shifted to OpenCV's pixel-centre convention)."""
        return cls(info.width(), info.height(), info.focal_x(), info.focal_y(), info.center_x() - 0.5,
                   info.center_y() - 0.5, 0.0, X_WC if X_WC is not None else RigidTransform())

    def camera_info(self) -> CameraInfo:
        """Drake's ``CameraInfo`` of these intrinsics (its centre measured from the top-left corner; no skew)."""
        return CameraInfo(self.width, self.height, self.fx, self.fy, self.cx + 0.5, self.cy + 0.5)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "camera") -> CameraModel:
        """From ``{width, height, fx, fy, cx, cy[, skew][, X_WC: 4x4][, mount_frame, X_MC: 4x4]}``; errors name
        the field."""
        if not isinstance(data, dict):
            raise UserError(f"{source}: a camera must be a mapping with width, height, fx, fy, cx, cy")
        unknown = set(data) - {"width", "height", "fx", "fy", "cx", "cy", "skew", "X_WC", "mount_frame", "X_MC"}
        if unknown:
            raise UserError(f"{source}: unknown field '{sorted(unknown)[0]}'")
        values: dict[str, Any] = {}
        for key in ("width", "height"):
            if key not in data:
                raise UserError(f"{source}: missing field '{key}'")
            value = data[key]
            whole = isinstance(value, int) or (isinstance(value, float) and value.is_integer())
            if isinstance(value, bool) or not whole or not 0 < value <= MAX_IMAGE_SIDE:
                raise UserError(f"{source}: field '{key}' must be a whole number of pixels from 1 to "
                                f"{MAX_IMAGE_SIDE} (got {value!r})")
            values[key] = int(value)
        for key in ("fx", "fy", "cx", "cy", "skew"):
            if key not in data and key != "skew":
                raise UserError(f"{source}: missing field '{key}'")
            value = data.get(key, 0.0)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(float(value)):
                raise UserError(f"{source}: field '{key}' must be a finite number (got {value!r})")
            values[key] = float(value)
        if values["fx"] <= 0 or values["fy"] <= 0:
            raise UserError(f"{source}: fx and fy must be positive (got {values['fx']}, {values['fy']})")
        X_WC = RigidTransform()
        if data.get("X_WC") is not None:
            X_WC = _rigid_transform(data["X_WC"], f"{source}: field 'X_WC'")
        mount = data.get("mount_frame")
        if (mount is None) != (data.get("X_MC") is None) or (mount is not None and not isinstance(mount, str)):
            raise UserError(f"{source}: fields 'mount_frame' (a body's name) and 'X_MC' (4x4) come together")
        X_MC = None if mount is None else _rigid_transform(data["X_MC"], f"{source}: field 'X_MC'")
        return cls(**values, X_WC=X_WC, mount_frame=mount, X_MC=X_MC)

    @classmethod
    def from_yaml(cls, path: str | Path) -> CameraModel:
        return cls.from_dict(read_yaml(path, "camera file"), str(path))

    def to_dict(self) -> dict[str, Any]:
        mount = {} if self.mount_frame is None else {"mount_frame": self.mount_frame,
                                                     "X_MC": self.X_MC.GetAsMatrix4().tolist()}
        return {"width": self.width, "height": self.height, "fx": self.fx, "fy": self.fy, "cx": self.cx,
                "cy": self.cy, "skew": self.skew, "X_WC": self.X_WC.GetAsMatrix4().tolist(), **mount}

    @property
    def focal_px(self) -> float:
        """The focal length in pixels: the geometric mean of fx and fy."""
        return float(np.sqrt(self.fx * self.fy))

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, self.skew, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def with_pose(self, X_WC: RigidTransform) -> CameraModel:
        return CameraModel(self.width, self.height, self.fx, self.fy, self.cx, self.cy, self.skew, X_WC,
                           self.mount_frame, self.X_MC)

    def project_camera(self, p_C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points in C (3,) or (N, 3) -> pixels (N, 2) as (u, v) and their depths z (N,)."""
        p = np.atleast_2d(np.asarray(p_C, dtype=float))
        z = p[:, 2]
        uv = (p @ self.K.T)[:, :2] / z[:, None]
        return uv, z

    def project(self, p_W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points in W -> pixels and depths."""
        p = np.atleast_2d(np.asarray(p_W, dtype=float))
        return self.project_camera((self.X_WC.inverse().multiply(p.T)).T)

    def deproject_camera(self, uv: np.ndarray, depth: np.ndarray | float) -> np.ndarray:
        """Pixels (N, 2) with depth z along the optical axis -> points in C (N, 3)."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        z = np.broadcast_to(np.asarray(depth, dtype=float), (uv.shape[0],))
        y = (uv[:, 1] - self.cy) / self.fy
        x = (uv[:, 0] - self.cx - self.skew * y) / self.fx
        return np.column_stack([x * z, y * z, z])

    def deproject(self, uv: np.ndarray, depth: np.ndarray | float) -> np.ndarray:
        """Pixels with depth -> points in W (N, 3)."""
        return (self.X_WC.multiply(self.deproject_camera(uv, depth).T)).T

    def ray_to_plane(self, uv: np.ndarray, height: float) -> np.ndarray:
        """Where the rays through pixels ``uv`` (N, 2) meet the horizontal plane z = ``height`` in W (N, 3): the
        position a colour camera alone gives of something lying on a table (pose-class). NaN for a ray that
        runs parallel to the plane or away from it."""
        directions = (self.X_WC.rotation().multiply(self.deproject_camera(uv, 1.0).T)).T
        origin = self.X_WC.translation()
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (height - origin[2]) / directions[:, 2]
        points = origin + t[:, None] * directions
        points[~(np.isfinite(t) & (t > 0))] = np.nan
        return points


def plane_region_mask(camera: CameraModel, X_WP: RigidTransform, area: tuple[tuple[float, float], tuple[float, float]],
                      margin: float = 0.0) -> np.ndarray:
    """HxW bool: the rectangle ``area`` ((x0, x1), (y0, y1), m) of the plane frame P at X_WP (a table's top), grown
    by ``margin``, as ``camera`` sees it."""
    (x0, x1), (y0, y1) = area
    corners_P = np.array([[x0 - margin, y0 - margin, 0.0], [x1 + margin, y0 - margin, 0.0],
                          [x1 + margin, y1 + margin, 0.0], [x0 - margin, y1 + margin, 0.0]])
    uv, _ = camera.project((X_WP.multiply(corners_P.T)).T)
    mask = np.zeros((camera.height, camera.width), np.uint8)
    cv2.fillConvexPoly(mask, np.rint(uv).astype(np.int32), 1)
    return mask.astype(bool)


def _rigid_transform(value: Any, where: str) -> RigidTransform:
    try:
        matrix = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise UserError(f"{where} must be a 4x4 matrix of numbers") from None
    if matrix.shape == (4, 4) and not np.all(np.isfinite(matrix)):
        raise UserError(f"{where} must hold finite numbers")
    if matrix.shape != (4, 4) or not np.allclose(matrix[3], [0, 0, 0, 1]):
        raise UserError(f"{where} must be a 4x4 homogeneous transform")
    R = matrix[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-4) or np.linalg.det(R) < 0:
        raise UserError(f"{where}: the rotation part is not a rotation matrix")
    return RigidTransform(RotationMatrix.ProjectToRotationMatrix(R), matrix[:3, 3])


def depth_with_gaps(depth: np.ndarray) -> np.ndarray:
    """A rendered or sensed depth image (HxW metres, 0 where nothing returned) with NaN for no return, as every
    estimator and the planning scene take it."""
    return np.where(depth > 0, depth, np.nan).astype(np.float32)


def read_rgb(path: str | Path) -> np.ndarray:
    """A colour image (PNG/JPEG) as HxWx3 uint8 RGB."""
    import cv2

    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise UserError(f"{path}: not a readable colour image")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def read_depth(path: str | Path) -> np.ndarray:
    """A depth image as HxW float32 metres, NaN where there is no return.

    16-bit PNG: millimetres, 0 = no return; float TIFF or ``.npy``: metres, 0/NaN/inf = no return.
    """
    import cv2

    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path}: depth file not found")
    if path.suffix.lower() == ".npy":
        try:
            depth = np.load(path, allow_pickle=False)
        except (ValueError, OSError) as e:
            raise UserError(f"{path}: not a readable .npy depth image ({e})") from None
        scale = 1.0
    else:
        depth = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if depth is None:
            raise UserError(f"{path}: not a readable depth image")
        if depth.dtype == np.uint16:
            scale = 1e-3
        elif depth.dtype in (np.float32, np.float64):
            scale = 1.0
        else:
            raise UserError(f"{path}: depth must be 16-bit millimetres or float metres (got {depth.dtype})")
    depth = np.asarray(depth, dtype=np.float32).squeeze()
    if depth.ndim != 2:
        raise UserError(f"{path}: depth must be a single-channel image (got shape {depth.shape})")
    depth = depth * np.float32(scale)
    depth[~np.isfinite(depth) | (depth <= 0)] = np.nan
    return depth
