"""Deprojection: a grasp rectangle in the image and the depth frame -> a top-down grasp in the world (paper 002,
sec. VI: the rectangle's centre and depth through the camera's K and [R|t] to the robot's base, theta to the wrist
angle, the opening in pixels to the gripper's opening in millimetres).

The camera is the calibrated one (:class:`~drake_grasp.perception.camera.CameraModel`: K with skew, X_WC from the
extrinsics). The depth under the rectangle gives two heights: the object's top (a high percentile of the points
between the jaws) and the surface it stands on (a low percentile of the points where the fingers go down, at the
rectangle's two ends). The centre, the opening's two ends and the jaw's are cast onto the plane of the object's
top, so the opening (m) and the yaw (rad, of the closing direction about W's z) are measured where the fingers
close, whatever the camera's tilt or skew. Nothing here reads the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.rectangles import GraspRectangle

TOP_PERCENTILE = 90.0  # of the heights between the jaws: the object's top (robust to depth noise at its edges)
SUPPORT_PERCENTILE = 20.0  # of the heights under the fingers' ends: the surface the object stands on
# A point belongs to the object (for its width between the jaws) above half its height over the support (a lying
# cylinder is widest there), and at least MIN_RISE above it (the depth's noise: a few mm at a metre)
MIN_RISE = 0.005
WIDTH_LINES = 5  # lines along the opening, spread across the jaw, whose object extents give its width
FINGER_STRIP = 0.25  # of the opening: the bands about the jaw lines the fingers go down into, each side of them


class DeprojectionError(ValueError):
    """The rectangle has no usable depth under it (off the image, or no returns)."""


@dataclass(frozen=True)
class TopDownGrasp:
    """A top-down grasp from a rectangle: where (W) its centre lies on the object's top, the closing direction's
    yaw about W's z (rad, folded into (-pi/2, pi/2]: the gripper is symmetric), the opening and jaw (m) at the
    object's top, and the heights (z_W) of that top and of the surface beside it."""

    p_W: np.ndarray
    yaw: float
    opening: float
    jaw: float
    top_height: float
    support_height: float
    width: float | None = None  # m: the object's extent between the jaws (depth above the support), None: unseen

    @property
    def object_height(self) -> float:
        return self.top_height - self.support_height


def _mask(shape: tuple[int, int], corners: np.ndarray) -> np.ndarray:
    mask = np.zeros(shape, np.uint8)
    cv2.fillConvexPoly(mask, np.rint(corners).astype(np.int32), 1)
    return mask.astype(bool)


def _heights(depth: np.ndarray, camera: CameraModel, mask: np.ndarray) -> np.ndarray:
    """z_W of the pixels of ``mask`` that have a return."""
    rows, cols = np.nonzero(mask & np.isfinite(depth) & (depth > 0))
    if len(rows) == 0:
        return np.empty(0)
    return camera.deproject(np.column_stack([cols, rows]).astype(float), depth[rows, cols])[:, 2]


def deproject(rectangle: GraspRectangle, depth: np.ndarray, camera: CameraModel) -> TopDownGrasp:
    """The top-down grasp of ``rectangle`` (full-image pixels) in the HxW ``depth`` frame (m along the optical axis,
    NaN: no return) of the calibrated ``camera``; :class:`DeprojectionError` when there is no depth to use."""
    depth = np.asarray(depth, float)
    corners = rectangle.corners()  # Cornell's order: p0 -> p1 along the opening, p1 -> p2 along a jaw
    axis = (corners[1] - corners[0]) / max(rectangle.opening, 1e-9)

    def band(inner: float, outer: float, end: int) -> np.ndarray:
        """The rectangle's jaw-wide band from ``inner`` to ``outer`` (fractions of the opening) past its centre
        towards end ``end`` (-1: p0's, +1: p1's)."""
        centre = np.array([rectangle.x, rectangle.y])
        across = np.array([-axis[1], axis[0]]) * rectangle.jaw / 2
        a, b = (centre + end * axis * rectangle.opening * f for f in (inner, outer))
        return np.array([a - across, b - across, b + across, a + across])

    between = _heights(depth, camera, _mask(depth.shape, band(-0.5 + FINGER_STRIP, 0.5 - FINGER_STRIP, 1)))
    # Where the fingers go down: about each jaw line, half inside the rectangle and half beyond it.
    ends = np.concatenate([_heights(depth, camera, _mask(depth.shape, band(0.5 - FINGER_STRIP, 0.5 + FINGER_STRIP,
                                                                           end))) for end in (-1, 1)])
    if len(between) == 0 or len(ends) == 0:
        raise DeprojectionError(f"no depth under the rectangle at ({rectangle.x:.0f}, {rectangle.y:.0f}) px")
    support = float(np.percentile(ends, SUPPORT_PERCENTILE))
    top = max(float(np.percentile(between, TOP_PERCENTILE)), support)
    centre = np.array([[rectangle.x, rectangle.y]])
    jaw_axis = np.array([-axis[1], axis[0]])
    points = camera.ray_to_plane(np.vstack([centre, centre - axis * rectangle.opening / 2,
                                            centre + axis * rectangle.opening / 2,
                                            centre - jaw_axis * rectangle.jaw / 2,
                                            centre + jaw_axis * rectangle.jaw / 2]), top)
    if not np.all(np.isfinite(points)):
        raise DeprojectionError(f"the rectangle at ({rectangle.x:.0f}, {rectangle.y:.0f}) px does not meet the "
                                f"plane z = {top:.3f} m in front of the camera")
    closing = points[2] - points[1]
    yaw = float(np.arctan2(closing[1], closing[0]))
    yaw = (yaw + np.pi / 2) % np.pi - np.pi / 2
    opening = float(np.linalg.norm(closing[:2]))
    return TopDownGrasp(p_W=points[0], yaw=yaw, opening=opening,
                        jaw=float(np.linalg.norm((points[4] - points[3])[:2])), top_height=top,
                        support_height=support,
                        width=_width(rectangle, axis, depth, camera, support + max(MIN_RISE, (top - support) / 2),
                                     opening))


def _width(rectangle: GraspRectangle, axis: np.ndarray, depth: np.ndarray, camera: CameraModel, level: float,
           opening: float) -> float | None:
    """The object's extent (m) along the opening between the jaws: on WIDTH_LINES lines across the jaw, from the
    first to the last pixel above height ``level``; their median (None: no line sees the object)."""
    across = np.array([-axis[1], axis[0]])
    steps = np.arange(-rectangle.opening / 2, rectangle.opening / 2 + 0.5, 0.5)  # px along the opening
    extents = []
    for offset in np.linspace(-rectangle.jaw / 3, rectangle.jaw / 3, WIDTH_LINES):
        uv = np.array([rectangle.x, rectangle.y]) + offset * across + steps[:, None] * axis
        rows, cols = np.rint(uv[:, 1]).astype(int), np.rint(uv[:, 0]).astype(int)
        inside = (rows >= 0) & (rows < depth.shape[0]) & (cols >= 0) & (cols < depth.shape[1])
        z = np.full(len(steps), np.nan)
        d = depth[rows[inside], cols[inside]]
        z[inside] = np.where(np.isfinite(d) & (d > 0), camera.deproject(uv[inside], np.nan_to_num(d))[:, 2], np.nan)
        on = np.nonzero(z > level)[0]
        if len(on):
            extents.append((steps[on[-1]] - steps[on[0]] + 1.0) * opening / max(rectangle.opening, 1e-9))
    return float(np.median(extents)) if extents else None
