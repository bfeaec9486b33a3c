"""Planar pose estimation from a homography and depth (the paper's sec. IV-B), made fast, accurate and honest.

A *planar target* is a reference image of a flat face (a book cover) with its physical size. The estimator

1. finds candidate regions: the targets are the strongly textured things in view, so a contrast-normalised
   corner-energy map at a quarter of the resolution, thresholded into blobs, gives the crops to search
   (the whole frame is the fallback when no blob yields a pose);
2. matches features of a crop (SIFT, or ORB) against reference features precomputed once over several
   scales and simulated tilts of the reference (ASIFT-like affine simulation), so that far and steeply
   tilted views still match; FLANN nearest neighbours with Lowe's ratio test against the nearest
   neighbour that lies elsewhere on the target (the same point seen in another simulated view is no rival);
3. fits the homography from the target plane (metres) to the image with MAGSAC and checks the warped
   cover quadrilateral (in front of the camera, convex, not mirrored, not tiny);
4. fits the plane of the cover to the depth pixels inside the quadrilateral (robustly), intersects the
   rays of the inlier keypoints with it and solves the rigid transform X_CO from the reference points on
   the plane by Kabsch with Huber reweighting; the sides of the quadrilateral measured on that plane must
   match the physical size of the cover.

Reference pixel convention (the book SDFs follow it): O at the centre of the plane, x along image
columns, y from the image's bottom row to its top row, z out of the plane; the image corner (col 0, row 0)
is at (-W/2, +H/2) and the centre of pixel (c, r) of a w x h image at ((c + 0.5) W/w - W/2, H/2 - (r + 0.5) H/h).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import cv2
import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_grasp.errors import UserError
from drake_grasp.perception.camera import CameraModel, read_rgb
from drake_grasp.perception.draw import draw_frame, draw_polygon, draw_text
from drake_grasp.perception.pose import PoseEstimate

Roi = tuple[int, int, int, int]  # x0, y0, x1, y1 (exclusive) in frame pixels

_ENERGY_SCALE = 4  # the candidate map is computed at 1/4 of the frame resolution


@dataclass
class PlanarTarget:
    """A flat textured face: its reference image (HxWx3 uint8 RGB) spans ``width_m`` x ``height_m``, at
    ``plane_offset_m`` above the object frame O along +z."""

    name: str
    image: np.ndarray
    width_m: float
    height_m: float
    plane_offset_m: float = 0.0

    def __post_init__(self) -> None:
        image = np.asarray(self.image)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise UserError(f"{self.name}: the reference image must be HxWx3 uint8 RGB (got {image.dtype} {image.shape})")
        if min(image.shape[:2]) < 32:
            raise UserError(f"{self.name}: the reference image is too small ({image.shape[1]}x{image.shape[0]} px)")
        if not (np.isfinite(self.width_m) and np.isfinite(self.height_m) and self.width_m > 0 and self.height_m > 0):
            raise UserError(f"{self.name}: the plane size must be positive (got {self.width_m} x {self.height_m} m)")

    @classmethod
    def from_file(cls, path: str | Path, width_m: float, height_m: float, name: str | None = None,
                  plane_offset_m: float = 0.0) -> PlanarTarget:
        """A user's photograph of a plane; errors name the file."""
        path = Path(path)
        if not path.is_file():
            raise UserError(f"{path}: reference image not found")
        try:
            return cls(name or path.stem, read_rgb(path), float(width_m), float(height_m), float(plane_offset_m))
        except UserError as e:
            message = str(e).split(": ", 1)[-1]
            raise UserError(f"{path}: {message}") from None
        except (TypeError, ValueError):
            raise UserError(f"{path}: the plane size must be two positive numbers in metres") from None

    @classmethod
    def for_object(cls, name: str) -> PlanarTarget:
        """The cover of a shipped book model ("sticker_book", "cartoon_book")."""
        from drake_grasp.assets.objects import COVER_LIFT
        from drake_grasp.assets.textures import COVER_SIZES, cover_filename
        from drake_grasp.paths import sdf_root

        if name not in COVER_SIZES:
            raise UserError(f"no planar target for '{name}'; known: {', '.join(sorted(COVER_SIZES))}")
        width, height = COVER_SIZES[name]
        return cls.from_file(sdf_root() / "textures" / cover_filename(name), width, height, name, COVER_LIFT)

    @property
    def corners_xy(self) -> np.ndarray:
        """The plane's corners (4, 2) in metres, ordered as the image's TL, TR, BR, BL."""
        w, h = self.width_m / 2, self.height_m / 2
        return np.array([[-w, h], [w, h], [w, -h], [-w, -h]])

    def pixels_to_plane(self, uv: np.ndarray, image_size: tuple[int, int]) -> np.ndarray:
        """Pixel centres (N, 2) of a ``(w, h)`` rendition of the image -> plane points (N, 2) in metres."""
        w, h = image_size
        uv = np.asarray(uv, dtype=float)
        return np.column_stack([(uv[:, 0] + 0.5) * self.width_m / w - self.width_m / 2,
                                self.height_m / 2 - (uv[:, 1] + 0.5) * self.height_m / h])


@dataclass(frozen=True)
class HomographyConfig:
    """Tuning of :class:`HomographyPoseEstimator`; the defaults suit 640x480 frames of 0.2 m covers at 0.5-1.2 m."""

    feature: Literal["sift", "orb"] = "sift"
    ratio: float = 0.8  # Lowe's ratio test
    min_inliers: int = 12
    ransac_threshold_px: float = 3.0
    ransac_iterations: int = 2000
    reference_sizes_px: tuple[int, ...] = (400, 200)  # long side of each reference scale
    reference_tilts_deg: tuple[float, ...] = (0.0, 45.0, 65.0)  # simulated tilts of the reference
    reference_directions: int = 4  # tilt directions in [0, 180) deg per non-zero tilt
    max_reference_keypoints: int = 600  # per simulated view
    max_frame_keypoints: int = 1000
    neighbours: int = 5  # searched per frame feature, for the ratio test's distinct rival
    roi_max_px: int = 288  # crops are scaled down to at most this long side (SIFT upsamples 2x itself)
    roi_min_px: int = 0  # and up to at least this one (ORB has no upsampled octave: ~400)
    max_candidates: int = 3  # textured blobs tried before the whole frame
    full_frame_fallback: bool = True
    min_quad_area_px: float = 400.0
    size_tolerance: float = 0.2  # relative error allowed in the cover's sides measured on the depth plane
    min_depth_fraction: float = 0.3  # of the pixels inside the quadrilateral
    threads: int | None = None  # cv2.setNumThreads during a call; None leaves OpenCV's setting


@dataclass
class _Features:
    xy: np.ndarray  # (N, 2) positions: plane metres (reference) or frame pixels (frame)
    descriptors: np.ndarray


class HomographyPoseEstimator:
    """Pose X_WO of a :class:`PlanarTarget` from an RGB-D frame; see the module docstring."""

    def __init__(self, target: PlanarTarget, config: HomographyConfig = HomographyConfig()):
        if config.feature not in ("sift", "orb"):
            raise UserError(f"unknown feature '{config.feature}'; known: orb, sift")
        self.target = target
        self.config = config
        self._reference = self._reference_features()
        if len(self._reference.xy) < config.min_inliers:
            raise UserError(f"{target.name}: the reference image has too little texture "
                            f"({len(self._reference.xy)} features)")
        self._frame_detector = self._detector(config.max_frame_keypoints)
        if config.feature == "sift":
            self._index = cv2.flann_Index(self._reference.descriptors, dict(algorithm=1, trees=4))
            self._search = dict(checks=48)
        else:
            self._index = cv2.flann_Index(self._reference.descriptors,
                                          dict(algorithm=6, table_number=8, key_size=16, multi_probe_level=1))
            self._search = dict(checks=64)

    # ------------------------------------------------------------------------------------ reference

    def _detector(self, max_keypoints: int) -> cv2.Feature2D:
        if self.config.feature == "sift":
            return cv2.SIFT_create(nfeatures=max_keypoints, contrastThreshold=0.03)
        return cv2.ORB_create(nfeatures=max_keypoints, scaleFactor=1.25, nlevels=6, edgeThreshold=19,
                              patchSize=19, fastThreshold=12)

    def _reference_features(self) -> _Features:
        """Features of every simulated view, their positions mapped back onto the plane."""
        config = self.config
        detector = self._detector(config.max_reference_keypoints)
        gray = _stretch(cv2.cvtColor(self.target.image, cv2.COLOR_RGB2GRAY))
        xy, descriptors = [], []
        for long_px in config.reference_sizes_px:
            scale = long_px / max(gray.shape)
            size = (max(8, round(gray.shape[1] * scale)), max(8, round(gray.shape[0] * scale)))
            base = cv2.resize(gray, size, interpolation=cv2.INTER_AREA)
            for view, mask, A_VB in _simulated_views(base, config.reference_tilts_deg, config.reference_directions):
                keypoints, d = detector.detectAndCompute(view, mask)
                if d is None or not keypoints:
                    continue
                uv_V = np.array([k.pt for k in keypoints])
                uv_B = cv2.transform(uv_V[None], cv2.invertAffineTransform(A_VB))[0]
                xy.append(self.target.pixels_to_plane(uv_B, size))
                descriptors.append(d)
        if not xy:
            return _Features(np.zeros((0, 2)), np.zeros((0, 32 if config.feature == "orb" else 128), np.float32))
        return _Features(np.vstack(xy), np.vstack(descriptors))

    # ------------------------------------------------------------------------------------ estimate

    def estimate(self, rgb: np.ndarray, depth: np.ndarray, camera: CameraModel) -> PoseEstimate:
        """The target's pose X_WO in this frame, or ``valid = False`` with the reason."""
        expected = (camera.height, camera.width)
        if rgb.shape[:2] != expected or depth.shape[:2] != expected:
            raise UserError(f"image size {rgb.shape[1]}x{rgb.shape[0]} / depth {depth.shape[1]}x{depth.shape[0]} "
                            f"does not match the camera's {camera.width}x{camera.height}")
        threads = cv2.getNumThreads()
        if self.config.threads is not None:
            cv2.setNumThreads(self.config.threads)
        try:
            return self._estimate(rgb, depth, camera)
        finally:
            cv2.setNumThreads(threads)

    def _estimate(self, rgb: np.ndarray, depth: np.ndarray, camera: CameraModel) -> PoseEstimate:
        gray = cv2.cvtColor(np.ascontiguousarray(rgb[:, :, :3]), cv2.COLOR_RGB2GRAY)
        rois = _candidate_rois(gray, self.config.max_candidates)
        full: Roi = (0, 0, gray.shape[1], gray.shape[0])
        if self.config.full_frame_fallback and full not in rois and gray.std() > 1.0:
            rois.append(full)
        best = PoseEstimate.invalid("no textured region in view", matches=0, inliers=0)
        for roi in rois:
            estimate = self._estimate_in(gray, depth, camera, roi)
            if estimate.valid:
                return estimate
            if _progress(estimate) > _progress(best):
                best = estimate
        return best

    def _estimate_in(self, gray: np.ndarray, depth: np.ndarray, camera: CameraModel, roi: Roi) -> PoseEstimate:
        """Match, fit and check inside one crop of the frame."""
        config = self.config
        frame = self._frame_features(gray, roi)
        xy, uv = self._match(frame)
        details = dict(roi=list(roi), matches=len(uv), inliers=0)
        if len(uv) < config.min_inliers:
            return PoseEstimate.invalid(f"too few feature matches ({len(uv)} < {config.min_inliers})", **details)
        # USAC rejects minimal samples whose orientation flips; image rows run along -y of the plane.
        flip = np.diag([1.0, -1.0, 1.0])
        H, mask = cv2.findHomography(xy * np.float32([1, -1]), uv, cv2.USAC_MAGSAC, config.ransac_threshold_px,
                                     maxIters=config.ransac_iterations, confidence=0.999)
        if H is None:
            return PoseEstimate.invalid("no homography fits the matches", **details)
        H = H @ flip
        inliers = mask.ravel().astype(bool)
        details["inliers"] = int(inliers.sum())
        if details["inliers"] < config.min_inliers:
            return PoseEstimate.invalid(f"too few homography inliers ({details['inliers']} < {config.min_inliers})",
                                        **details)
        corners_uv, problem = _warp_quad(H, self.target.corners_xy, config.min_quad_area_px)
        if problem:
            return PoseEstimate.invalid(f"implausible cover quadrilateral: {problem}", **details)
        details["corners_uv"] = corners_uv.tolist()
        plane, problem = _depth_plane(depth, camera, corners_uv, config.min_depth_fraction)
        if problem:
            return PoseEstimate.invalid(problem, **details)
        problem = self._check_size(camera, plane, corners_uv)
        if problem:
            return PoseEstimate.invalid(problem, **details)
        p_CQ = _ray_plane(camera, uv[inliers], plane)
        p_OQ = np.column_stack([xy[inliers], np.full(details["inliers"], self.target.plane_offset_m)])
        X_CO, rms = _robust_rigid_fit(p_OQ, p_CQ)
        details["residual_m"] = rms
        ratio = details["inliers"] / details["matches"]
        quality = ratio * min(1.0, details["inliers"] / (4.0 * config.min_inliers))
        return PoseEstimate(True, camera.X_WC @ X_CO, float(quality), "", details)

    def _frame_features(self, gray: np.ndarray, roi: Roi) -> _Features:
        """Features of one crop, rescaled to the configured size band; positions in frame pixels."""
        x0, y0, x1, y1 = roi
        crop = gray[y0:y1, x0:x1]
        long_side = max(crop.shape)
        scale = min(self.config.roi_max_px / long_side, max(1.0, self.config.roi_min_px / long_side))
        if scale != 1.0:
            size = (max(1, round(crop.shape[1] * scale)), max(1, round(crop.shape[0] * scale)))
            crop = cv2.resize(crop, size, interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
        keypoints, descriptors = self._frame_detector.detectAndCompute(_stretch(crop), None)
        if descriptors is None or not keypoints:
            return _Features(np.zeros((0, 2)), self._reference.descriptors[:0])
        sx, sy = crop.shape[1] / (x1 - x0), crop.shape[0] / (y1 - y0)
        uv = np.array([k.pt for k in keypoints])
        uv = np.column_stack([(uv[:, 0] + 0.5) / sx - 0.5 + x0, (uv[:, 1] + 0.5) / sy - 0.5 + y0])
        return _Features(uv, descriptors)

    def _match(self, frame: _Features) -> tuple[np.ndarray, np.ndarray]:
        """Ratio-tested matches as (plane points (N, 2) m, frame pixels (N, 2)), float32."""
        k = min(self.config.neighbours, len(self._reference.xy))
        if len(frame.xy) == 0 or k < 2:
            return np.zeros((0, 2), np.float32), np.zeros((0, 2), np.float32)
        index, distance = self._index.knnSearch(frame.descriptors, k, params=self._search)
        distance = np.sqrt(np.maximum(distance, 0)) if self.config.feature == "sift" else distance.astype(float)
        ref = self._reference.xy
        # The rival is the nearest neighbour farther than 2 % of the plane's diagonal from the best one.
        radius = 0.02 * np.hypot(self.target.width_m, self.target.height_m)
        apart = np.linalg.norm(ref[index[:, 1:]] - ref[index[:, :1]], axis=2) > radius
        first = np.argmax(apart, axis=1)
        rival = np.where(apart.any(axis=1), distance[np.arange(len(index)), first + 1], np.inf)
        keep = (index[:, 0] >= 0) & (distance[:, 0] < self.config.ratio * rival)
        return ref[index[keep, 0]].astype(np.float32), frame.xy[keep].astype(np.float32)

    def _check_size(self, camera: CameraModel, plane: np.ndarray, corners_uv: np.ndarray) -> str:
        """'' when the quadrilateral's sides, measured on the depth plane, match the plane's size."""
        p_C = _ray_plane(camera, corners_uv, plane)
        sides = np.linalg.norm(p_C - np.roll(p_C, -1, axis=0), axis=1)  # TL-TR, TR-BR, BR-BL, BL-TL
        expected = np.array([self.target.width_m, self.target.height_m] * 2)
        error = np.abs(sides / expected - 1.0)
        if error.max() > self.config.size_tolerance:
            side = int(np.argmax(error))
            return (f"cover size inconsistent with depth (a side measures {sides[side] * 1000:.0f} mm, "
                    f"expected {expected[side] * 1000:.0f} mm)")
        return ""


def annotate(rgb: np.ndarray, estimate: PoseEstimate, camera: CameraModel) -> np.ndarray:
    """A copy of ``rgb`` with the cover quadrilateral, the estimated frame and a status line drawn on it."""
    out = np.ascontiguousarray(rgb[:, :, :3]).copy()
    corners = estimate.details.get("corners_uv")
    if corners is not None:
        draw_polygon(out, np.asarray(corners), (255, 255, 0) if estimate.valid else (255, 80, 80))
    if estimate.valid and estimate.X_WO is not None:
        draw_frame(out, camera, estimate.X_WO, length=0.06)
        text = (f"inliers {estimate.details.get('inliers', 0)}/{estimate.details.get('matches', 0)}"
                f"  quality {estimate.quality:.2f}")
        draw_text(out, text, colour=(255, 255, 0))
    else:
        draw_text(out, f"no pose: {estimate.reason}", colour=(255, 80, 80))
    return out


# ---------------------------------------------------------------------------------------- helpers


def _stretch(gray: np.ndarray) -> np.ndarray:
    """Intensities stretched so the 1st..99th percentiles span 0..255 (dim frames keep their keypoints)."""
    low, high = np.percentile(gray[::2, ::2], (1, 99))
    if high - low < 1.0:
        return gray
    return cv2.convertScaleAbs(gray, alpha=255.0 / (high - low), beta=-255.0 * low / (high - low))


def _simulated_views(base: np.ndarray, tilts_deg: tuple[float, ...], directions: int):
    """(view, mask, A_VB) per simulated tilt: the image rotated by a direction, then compressed along x by
    1/cos(tilt) after an anti-aliasing blur (ASIFT); A_VB (2x3) maps base pixels to view pixels."""
    h, w = base.shape
    ones = np.full_like(base, 255)
    for tilt in tilts_deg:
        t = 1.0 / np.cos(np.radians(tilt))
        for phi in (np.arange(directions) * 180.0 / directions if tilt > 0 else [0.0]):
            c, s = np.cos(np.radians(phi)), np.sin(np.radians(phi))
            R = np.array([[c, s], [-s, c]])
            box = np.array([[0, 0], [w - 1, 0], [w - 1, h - 1], [0, h - 1]], float) @ R.T
            low = box.min(axis=0)
            A_RB = np.hstack([R, -low[:, None]])
            rotated_size = tuple(int(np.ceil(v)) + 1 for v in box.max(axis=0) - low)
            view = cv2.warpAffine(base, A_RB, rotated_size, flags=cv2.INTER_LINEAR, borderValue=128)
            mask = cv2.warpAffine(ones, A_RB, rotated_size, flags=cv2.INTER_NEAREST)
            if t > 1.0:
                view = cv2.GaussianBlur(view, (0, 0), sigmaX=0.8 * np.sqrt(t * t - 1), sigmaY=0.01)
                width = max(8, round(rotated_size[0] / t))
                sx = width / rotated_size[0]
                view = cv2.resize(view, (width, rotated_size[1]), interpolation=cv2.INTER_LINEAR)
                mask = cv2.resize(mask, (width, rotated_size[1]), interpolation=cv2.INTER_NEAREST)
                S = np.array([[sx, 0, 0.5 * sx - 0.5], [0, 1, 0], [0, 0, 1]])
                A_VB = (S @ np.vstack([A_RB, [0, 0, 1]]))[:2]
            else:
                A_VB = A_RB
            yield view, cv2.erode(mask, np.ones((5, 5), np.uint8)), A_VB


def _candidate_rois(gray: np.ndarray, count: int) -> list[Roi]:
    """Up to ``count`` crops around the most strongly textured blobs, strongest first."""
    h, w = gray.shape
    small = cv2.resize(gray, (w // _ENERGY_SCALE, h // _ENERGY_SCALE), interpolation=cv2.INTER_AREA)
    small = small.astype(np.float32)
    energy = cv2.blur(cv2.cornerMinEigenVal(small, 3, 3), (5, 5)) / (cv2.blur(small, (5, 5)) + 8.0) ** 2
    peak = float(energy.max())
    if peak < 0.01:
        return []
    mask = (energy > max(0.004, 0.05 * peak)).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    blobs = []
    for i in range(1, n):
        x, y, bw, bh, area = stats[i]
        if area < 12:
            continue
        score = float(energy[labels == i].sum())
        pad = 2 + 0.1 * max(bw, bh)
        roi = (int(max(0, (x - pad) * _ENERGY_SCALE)), int(max(0, (y - pad) * _ENERGY_SCALE)),
               int(min(w, (x + bw + pad) * _ENERGY_SCALE)), int(min(h, (y + bh + pad) * _ENERGY_SCALE)))
        blobs.append((score, roi))
    return [roi for _, roi in sorted(blobs, reverse=True)[:count]]


def _warp_quad(H: np.ndarray, corners_xy: np.ndarray, min_area: float) -> tuple[np.ndarray, str]:
    """The plane's corners warped by H, and '' or what makes the quadrilateral implausible."""
    p = np.column_stack([corners_xy, np.ones(4)]) @ H.T
    if np.any(p[:, 2] * np.sign(p[0, 2]) <= 1e-9 * np.abs(p[:, 2]).max()):
        return np.zeros((4, 2)), "it crosses the horizon of the plane"
    uv = p[:, :2] / p[:, 2:]
    edges = np.roll(uv, -1, axis=0) - uv
    turns = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    if np.all(turns < 0):
        return uv, "mirrored (the back of the plane)"
    if not np.all(turns > 0):
        return uv, "not convex"
    area = 0.5 * float(np.sum(uv[:, 0] * np.roll(uv[:, 1], -1) - np.roll(uv[:, 0], -1) * uv[:, 1]))
    if area < min_area:
        return uv, f"too small ({area:.0f} px^2)"
    return uv, ""


def _depth_plane(depth: np.ndarray, camera: CameraModel, corners_uv: np.ndarray,
                 min_fraction: float) -> tuple[np.ndarray, str]:
    """Plane (n, d) with n . p_C = d, |n| = 1, n towards the camera, fitted robustly to the depth inside
    the quadrilateral shrunk by 15 % (edge pixels mix with the background); or a reason for no plane."""
    h, w = depth.shape
    centre = corners_uv.mean(axis=0)
    inner = centre + 0.85 * (corners_uv - centre)
    x0, y0 = np.maximum(np.floor(inner.min(axis=0)).astype(int), 0)
    x1, y1 = np.minimum(np.ceil(inner.max(axis=0)).astype(int) + 1, [w, h])
    if x1 - x0 < 2 or y1 - y0 < 2:
        return np.zeros(4), "the cover lies outside the depth image"
    mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
    cv2.fillConvexPoly(mask, np.round((inner - [x0, y0]) * 16).astype(np.int32), 1, cv2.LINE_8, 4)
    rows, cols = np.nonzero(mask)
    stride = max(1, len(rows) // 3000)
    rows, cols = rows[::stride] + y0, cols[::stride] + x0
    z = depth[rows, cols].astype(float)
    good = np.isfinite(z) & (z > 0)
    if good.sum() < max(30, min_fraction * len(z)):
        return np.zeros(4), f"no depth on the cover ({good.sum()} of {len(z)} pixels)"
    p_C = camera.deproject_camera(np.column_stack([cols[good], rows[good]]), z[good])
    keep = np.ones(len(p_C), bool)
    for _ in range(4):
        centroid = p_C[keep].mean(axis=0)
        normal = np.linalg.svd(p_C[keep] - centroid, full_matrices=False)[2][2]
        residual = np.abs((p_C - centroid) @ normal)
        sigma = 1.4826 * np.median(residual[keep])
        keep = residual < max(3.0 * sigma, 1e-4)
    if keep.mean() < 0.5:
        return np.zeros(4), "the depth inside the cover is not planar"
    if normal @ centroid > 0:
        normal = -normal
    return np.append(normal, normal @ centroid), ""


def _ray_plane(camera: CameraModel, uv: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """Pixels (N, 2) -> where their rays meet the plane (n, d), in C (N, 3)."""
    rays = camera.deproject_camera(uv, 1.0)
    return rays * (plane[3] / (rays @ plane[:3]))[:, None]


def _robust_rigid_fit(p_OQ: np.ndarray, p_CQ: np.ndarray, iterations: int = 3) -> tuple[RigidTransform, float]:
    """X_CO minimising the Huber-weighted distances |X_CO p_OQ - p_CQ| (Kabsch), and the weighted RMS (m)."""
    weights = np.ones(len(p_OQ))
    for _ in range(iterations):
        wn = weights / weights.sum()
        a, b = wn @ p_OQ, wn @ p_CQ
        U, _, Vt = np.linalg.svd(((p_OQ - a) * wn[:, None]).T @ (p_CQ - b))
        D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
        R_CO = (U @ D @ Vt).T
        p_CO = b - R_CO @ a
        residual = np.linalg.norm(p_OQ @ R_CO.T + p_CO - p_CQ, axis=1)
        scale = max(1.4826 * float(np.median(residual)), 1e-4)
        weights = np.minimum(1.0, 1.5 * scale / np.maximum(residual, 1e-12))
    rms = float(np.sqrt(np.sum(weights * residual**2) / weights.sum()))
    return RigidTransform(RotationMatrix(R_CO), p_CO), rms


def _progress(estimate: PoseEstimate) -> tuple[int, int, int]:
    """How far an attempt got, to report the most telling failure: (quad found, inliers, matches)."""
    d = estimate.details
    return int("corners_uv" in d), int(d.get("inliers", 0)), int(d.get("matches", 0))
