"""Colour-marker pose of a linear tool (trained-grasp paper, section IV-A and eq. 1).

A yellow and a green marker sphere sit at the tool's two ends. Each marker is segmented in HSV, its
surface points are deprojected from depth, and its centre is found by a least-squares sphere fit with
the marker's known radius (surface points are not the centre: a plain centroid sits about 2r/3 short of
it along the line of sight). The direction u from the yellow to the green centre gives the paper's
direction cosines (eq. 1) and the object's x axis; the origin is the tool's model frame O, midway
between the marker centres.

Roll about x is not seen by two points. It is resolved per tool:

* ``"body_plane"`` (the flat wrench): the tool body's own depth points between the markers. Their spread
  across x is wide face-on (the 2 cm bar) and narrow edge-on (its 6 mm thickness); the face normal is the
  direction of least spread in the first case and of most spread in the second. The wrench is the same
  after a half turn about x, so z is chosen to face the camera.
* ``"canonical"`` (the screwdriver, symmetric about x): z is the world's up direction made perpendicular
  to x (the camera's up where x is vertical). Any roll is the same screwdriver pose.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import cv2
import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_grasp.catalogue import MARKER_RADIUS, OBJECTS, Symmetry, object_spec, objects_seen_by
from drake_grasp.errors import UserError
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.detections import PoseEstimate
from drake_grasp.perception.drawing import draw_frame, draw_text

MARKER_CANDIDATES = 3  # blobs of each colour considered (other tools in view may carry the same colours)


@dataclass(frozen=True)
class HsvRange:
    """An OpenCV HSV box (H in 0..180, S and V in 0..255)."""

    lower: tuple[int, int, int]
    upper: tuple[int, int, int]


@dataclass(frozen=True)
class MarkerConfig:
    yellow: HsvRange = HsvRange((20, 120, 30), (35, 255, 255))
    green: HsvRange = HsvRange((45, 120, 25), (85, 255, 255))
    min_pixels: int = 10  # smallest marker blob accepted
    span_tolerance: float = 0.2  # |u| may differ from the model's marker distance by this fraction
    body_band_m: float = 0.025  # body points lie within this distance of the marker axis
    body_plane_tolerance_m: float = 0.001  # a body point within this of the face's plane is on it


@dataclass(frozen=True)
class MarkerTool:
    """What the estimator knows of a tool: marker radius, distance between markers, how to get roll."""

    name: str
    half_span: float
    roll: str  # "body_plane" | "canonical"
    symmetry: Symmetry
    marker_radius: float = MARKER_RADIUS

    @classmethod
    def for_object(cls, name: str) -> MarkerTool:
        spec = object_spec(name) if name in OBJECTS else None
        if spec is None or spec.markers is None:
            raise UserError(f"unknown colour-marker object '{name}' (known: {', '.join(objects_seen_by('color-markers'))})")
        return cls(name, spec.markers.half_span, spec.markers.roll, spec.symmetry, spec.markers.radius)


@dataclass
class _Marker:
    centroid_uv: np.ndarray
    pixels: int
    p_CM: np.ndarray  # marker centre in the camera frame
    residual: float  # RMS of the sphere fit (m)


def _blobs(mask: np.ndarray, min_pixels: int, count: int = 1) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The ``count`` largest connected blobs of ``mask`` with ``min_pixels`` each, largest first: each blob's
    own mask, its (x, y, w, h, area) stats and its centroid (u, v)."""
    found, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    order = 1 + np.argsort(-stats[1:, cv2.CC_STAT_AREA], kind="stable")[:count]
    return [((labels == i).astype(np.uint8), stats[i], centroids[i]) for i in order
            if stats[i, cv2.CC_STAT_AREA] >= min_pixels]


def _ransac_line(points: np.ndarray, tolerance: float, trials: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """The 2-D line through most of ``points`` (N, 2): its unit direction (total least squares over its
    inliers) and the inlier mask. Deterministic: the same points give the same line."""
    rng = np.random.default_rng(len(points))
    pairs = rng.integers(0, len(points), size=(trials, 2))
    d = points[pairs[:, 1]] - points[pairs[:, 0]]
    norms = np.linalg.norm(d, axis=1)
    d = d[norms > 1e-4] / norms[norms > 1e-4, None]
    origins = points[pairs[norms > 1e-4, 0]]
    normals = np.column_stack([-d[:, 1], d[:, 0]])
    distances = np.abs(np.einsum("tk,nk->tn", normals, points) - np.sum(normals * origins, axis=1)[:, None])
    inliers = distances[np.argmax((distances < tolerance).sum(axis=1))] < tolerance
    centred = points[inliers] - points[inliers].mean(axis=0)
    direction = np.linalg.svd(centred, full_matrices=False)[2][0]
    return direction, inliers


def direction_cosines(u: np.ndarray) -> np.ndarray:
    """Eq. 1: the angles (gamma, beta, alpha) between u and the x, y and z axes, in radians."""
    return np.arccos(np.clip(u / np.linalg.norm(u), -1.0, 1.0))


def fit_sphere_centre(points: np.ndarray, radius: float, p_camera: np.ndarray | None = None,
                      iterations: int = 8) -> tuple[np.ndarray, float]:
    """Centre of a sphere of known ``radius`` through surface ``points`` (N, 3) seen from ``p_camera``
    (default: the origin); Gauss-Newton from the centroid pushed 2r/3 away from the camera."""
    origin = np.zeros(3) if p_camera is None else p_camera
    centroid = points.mean(axis=0)
    ray = (centroid - origin) / np.linalg.norm(centroid - origin)
    centre = centroid + (2.0 / 3.0) * radius * ray
    keep = np.ones(len(points), dtype=bool)
    for i in range(iterations):
        offsets = points[keep] - centre
        distances = np.linalg.norm(offsets, axis=1)
        J = -offsets / distances[:, None]
        r = distances - radius
        centre = centre + np.linalg.solve(J.T @ J + 1e-12 * np.eye(3), -J.T @ r)
        if i == 2:  # drop mixed pixels at the rim (background depth under marker colour)
            residual = np.abs(np.linalg.norm(points - centre, axis=1) - radius)
            keep = residual < max(0.003, 3.0 * np.median(residual))
            if keep.sum() < 4:
                keep[:] = True
    residual = np.linalg.norm(points[keep] - centre, axis=1) - radius
    return centre, float(np.sqrt(np.mean(residual**2)))


class ColorMarkerPoseEstimator:
    """Pose X_WO of a marker-carrying tool from one colour image, its depth image and the camera."""

    def __init__(self, tool: MarkerTool, config: MarkerConfig = MarkerConfig()):
        self.tool = tool
        self.config = config
        self._kernel = np.ones((3, 3), np.uint8)
        self._pool = np.ones((2, 2), np.uint8)

    def estimate(self, rgb: np.ndarray, depth: np.ndarray, camera: CameraModel) -> PoseEstimate:
        hsv = cv2.cvtColor(np.ascontiguousarray(rgb[:, :, :3]), cv2.COLOR_RGB2HSV)
        candidates = {}
        for colour in ("yellow", "green"):
            candidates[colour] = self._find_markers(hsv, depth, camera, getattr(self.config, colour))
            if not candidates[colour]:
                return PoseEstimate.invalid(f"no {colour} marker")
        # Other tools with the same colours may be in view: the pair of blobs as far apart as this tool's.
        expected = 2.0 * self.tool.half_span
        yellow, green = min(itertools.product(candidates["yellow"], candidates["green"]),
                            key=lambda pair: abs(np.linalg.norm(pair[1].p_CM - pair[0].p_CM) - expected))
        u_C = green.p_CM - yellow.p_CM
        span = float(np.linalg.norm(u_C))
        details = {"yellow_uv": yellow.centroid_uv.tolist(), "green_uv": green.centroid_uv.tolist(),
                   "marker_pixels": [yellow.pixels, green.pixels], "span_m": span}
        if abs(span - expected) > self.config.span_tolerance * expected:
            return PoseEstimate.invalid(f"markers {span:.3f} m apart, the {self.tool.name}'s are {expected:.3f} m",
                                        **details)
        x_C = u_C / span
        p_CO = 0.5 * (yellow.p_CM + green.p_CM)
        R_WC = camera.X_WC.rotation()
        if self.tool.roll == "body_plane":
            z_C = self._body_normal(depth, camera, yellow, green, p_CO, x_C)
        else:
            z_C = self._canonical_up(R_WC, x_C)
        if z_C is None:
            return PoseEstimate.invalid("too few tool-body points to resolve roll", **details)
        y_C = np.cross(z_C, x_C)
        R_CO = RotationMatrix(np.column_stack([x_C, y_C / np.linalg.norm(y_C), z_C]))
        X_WO = camera.X_WC @ RigidTransform(R_CO, p_CO)
        residual = max(yellow.residual, green.residual)
        quality = float(np.clip(1.0 - abs(span - expected) / (self.config.span_tolerance * expected), 0, 1)
                        * np.clip(1.0 - residual / 0.004, 0.1, 1.0))
        u_W = R_WC.multiply(u_C)
        details |= {"direction_cosines_deg": np.degrees(direction_cosines(u_W)).tolist(), "fit_residual_m": residual}
        return PoseEstimate(valid=True, X_WO=X_WO, quality=quality, details=details)

    def _find_markers(self, hsv: np.ndarray, depth: np.ndarray, camera: CameraModel, hsv_range: HsvRange
                      ) -> list[_Marker]:
        """Marker candidates of one colour, from the largest blobs (up to ``MARKER_CANDIDATES``)."""
        mask = cv2.inRange(hsv, hsv_range.lower, hsv_range.upper)
        # Blobs are found on a 2x2 max-pooled mask (no small blob lost), then cut out at full resolution.
        pooled = cv2.resize(cv2.dilate(mask, self._pool), (mask.shape[1] // 2, mask.shape[0] // 2),
                            interpolation=cv2.INTER_NEAREST)
        markers = []
        for _, coarse, _ in _blobs(pooled, max(2, self.config.min_pixels // 4), MARKER_CANDIDATES):
            marker = self._refine(mask, depth, camera, coarse)
            if marker is not None:
                markers.append(marker)
        return markers

    def _refine(self, mask: np.ndarray, depth: np.ndarray, camera: CameraModel, coarse: np.ndarray
                ) -> _Marker | None:
        """The marker in a coarse blob's box: its largest full-resolution blob, its sphere centre from depth."""
        bx, by, bw, bh = (int(v) for v in coarse[:4])
        x, y = max(0, 2 * bx - 2), max(0, 2 * by - 2)
        found = _blobs(np.ascontiguousarray(mask[y:2 * (by + bh) + 2, x:2 * (bx + bw) + 2]), self.config.min_pixels)
        if not found:
            return None
        blob, stats, centroid = found[0]
        inner = cv2.erode(blob, self._kernel) if min(blob.shape) > 6 else blob
        rows, cols = np.nonzero(inner)
        z = depth[y + rows, x + cols]
        ok = np.isfinite(z) & (z > 0)
        if ok.sum() < 4:
            return None
        uv = np.column_stack([x + cols[ok], y + rows[ok]]).astype(float)
        points = camera.deproject_camera(uv, z[ok])
        # Keep the blob's nearest surface: drop depth from behind the marker (its rim and background).
        near = points[:, 2] < np.median(points[:, 2]) + 2.0 * self.tool.marker_radius
        centre, residual = fit_sphere_centre(points[near], self.tool.marker_radius)
        return _Marker(np.asarray(centroid) + [x, y], int(stats[cv2.CC_STAT_AREA]), centre, residual)

    def _body_normal(self, depth: np.ndarray, camera: CameraModel, yellow: _Marker, green: _Marker,
                     p_CO: np.ndarray, x_C: np.ndarray) -> np.ndarray | None:
        """The flat tool's face normal from its own depth points between the two markers."""
        r = self.tool.marker_radius
        band = self.config.body_band_m
        # Pixels in the image band around the segment joining the markers (at most ~2000 of them).
        a, b = yellow.centroid_uv, green.centroid_uv
        half_width = max(4.0, band * camera.fx / max(p_CO[2], 0.1))
        lo = np.floor(np.minimum(a, b) - half_width).astype(int).clip(0)
        hi = np.ceil(np.maximum(a, b) + half_width).astype(int)
        hi = np.minimum(hi, [camera.width - 1, camera.height - 1])
        band_pixels = np.linalg.norm(b - a) * 2 * half_width
        step = max(1, int(np.sqrt(band_pixels / 2000)))
        vv, uu = np.mgrid[lo[1]:hi[1] + 1:step, lo[0]:hi[0] + 1:step]
        t = np.clip(((uu - a[0]) * (b[0] - a[0]) + (vv - a[1]) * (b[1] - a[1])) / max(np.sum((b - a) ** 2), 1.0), 0, 1)
        in_band = np.hypot(uu - a[0] - t * (b[0] - a[0]), vv - a[1] - t * (b[1] - a[1])) < half_width
        z = depth[vv, uu]
        ok = in_band & np.isfinite(z) & (z > 0)
        points = camera.deproject_camera(np.column_stack([uu[ok], vv[ok]]).astype(float), z[ok])
        q = points - p_CO
        along = q @ x_C
        q_perp = q - np.outer(along, x_C)
        within = (np.abs(along) < self.tool.half_span - r - 0.004) & (np.linalg.norm(q_perp, axis=1) < band)
        q_perp = q_perp[within]
        if len(q_perp) < 15:
            return None
        # In the cross-section across x the visible surface is one or two segments: the 2 cm face and
        # the 6 mm side. Find the dominant one (RANSAC line), then tell which it is by its length.
        e1 = np.cross(x_C, [0.0, 0.0, 1.0] if abs(x_C[2]) < 0.9 else [1.0, 0.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(x_C, e1)
        section = q_perp @ np.column_stack([e1, e2])
        direction, inliers = _ransac_line(section, tolerance=self.config.body_plane_tolerance_m)
        if inliers.sum() < 10:
            return None
        along_line = section[inliers] @ direction
        length = np.percentile(along_line, 97) - np.percentile(along_line, 3)
        line_normal = np.array([-direction[1], direction[0]])
        normal_2d = line_normal if length > 0.012 else direction  # face seen, or only the side
        normal = normal_2d[0] * e1 + normal_2d[1] * e2
        normal = normal - (normal @ x_C) * x_C
        normal /= np.linalg.norm(normal)
        return -normal if normal @ p_CO > 0 else normal

    @staticmethod
    def _canonical_up(R_WC: RotationMatrix, x_C: np.ndarray) -> np.ndarray:
        """World up made perpendicular to x (camera up, -y_C, where x is near vertical)."""
        up_C = R_WC.inverse().multiply(np.array([0.0, 0.0, 1.0]))
        if abs(up_C @ x_C) > 0.98:
            up_C = np.array([0.0, -1.0, 0.0])
        z = up_C - (up_C @ x_C) * x_C
        return z / np.linalg.norm(z)


def annotate(rgb: np.ndarray, estimate: PoseEstimate, camera: CameraModel, *, row: int = 0) -> np.ndarray:
    """The markers found and the estimated object frame, drawn on a copy of ``rgb``, the status on caption row
    ``row``."""
    out = np.ascontiguousarray(rgb[:, :, :3]).copy()
    for key, colour in (("yellow_uv", (255, 255, 0)), ("green_uv", (0, 255, 0))):
        if key in estimate.details:
            u, v = (int(round(c)) for c in estimate.details[key])
            cv2.circle(out, (u, v), 9, colour, 2, cv2.LINE_AA)
    if estimate.valid:
        draw_frame(out, camera, estimate.X_WO, length=0.06)
        angles = estimate.details.get("direction_cosines_deg")
        if angles:
            draw_text(out, "direction cosines (deg): " + ", ".join(f"{a:.1f}" for a in angles), row)
    else:
        draw_text(out, f"no pose: {estimate.reason}", row, colour=(255, 120, 120))
    return out
