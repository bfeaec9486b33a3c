"""Planar pose estimation from a homography and depth (the paper's sec. IV-B), made fast, accurate and honest.

A *planar target* is a reference image of a flat face (a book cover) with its physical size. The estimator

1. finds candidate regions: the targets are the strongly textured things in view, so a contrast-normalised
   corner-energy map at a quarter of the resolution, thresholded into blobs, gives the crops to search;
   the strongest blob is retried with a stronger contrast equalisation (a cover lit at a grazing angle is
   nearly black), and the whole frame, scaled down, is the last resort;
2. detects SIFT (or ORB) features in a crop scaled to a fixed size and contrast-equalised (CLAHE) and
   matches them against reference features precomputed once over several scales and simulated tilts of
   the reference (ASIFT-like affine simulation), so that far and steeply tilted views still match: FLANN
   nearest neighbours, Lowe's ratio test against the nearest neighbour that lies elsewhere on the target
   (the same point seen in another simulated view is no rival); keypoint positions are corrected for
   OpenCV's sub-pixel offsets, which alone are worth a millimetre;
3. fits the homography from the target plane (metres) to the image with MAGSAC and checks the warped
   cover quadrilateral (in front of the camera, convex, not mirrored, not tiny);
   when this finds no pose on the strongest candidate (small, dim or weakly textured covers: photographs),
   a rescue pass searches it again: the candidate merged with the blobs overlapping it and trimmed, enlarged
   to a larger size, its exposure evened out (a log curve lifts a dark cover before CLAHE), SIFT at a lower
   contrast threshold and a looser ratio test; a homography seeded by a few inliers then gathers the matches
   it predicts (guided matching), and a hypothesis reaching out of its crop is searched once more around
   itself. A pose the ratio-tested matches alone do not support must also pass a photometric check: the
   frame rectified by the homography must correlate with the reference image;
4. fits the plane of the cover to the depth pixels inside the quadrilateral (robustly), intersects the
   rays of the inlier keypoints with it and solves the rigid transform X_CO from the reference points on
   the plane by Kabsch with Huber reweighting; the sides of the quadrilateral measured on that plane must
   match the physical size of the cover.

Reference pixel convention (the book SDFs follow it): O at the centre of the plane, x along image
columns, y from the image's bottom row to its top row, z out of the plane; the image corner (col 0, row 0)
is at (-W/2, +H/2) and the centre of pixel (c, r) of a w x h image at ((c + 0.5) W/w - W/2, H/2 - (r + 0.5) H/h).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import cv2
import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_grasp.catalogue import COVER_LIFT, COVER_SIZES, cover_texture
from drake_grasp.errors import UserError
from drake_grasp.paths import sdf_root
from drake_grasp.perception.camera import CameraModel, read_rgb
from drake_grasp.perception.detections import PoseEstimate
from drake_grasp.perception.drawing import draw_frame, draw_polygon, draw_text

Roi = tuple[int, int, int, int]  # x0, y0, x1, y1 (exclusive) in frame pixels

_ENERGY_SCALE = 4  # the candidate map is computed at 1/4 of the frame resolution
_ORB_SCALE = 1.25  # ORB's pyramid step
_TEXTURE_THRESHOLD = 0.006  # of the contrast-normalised corner energy; covers in dim light reach ~0.01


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
        problem = _target_problem(self.image, self.width_m, self.height_m, self.plane_offset_m)
        if problem:
            raise UserError(f"{self.name}: {problem}")

    @classmethod
    def from_file(cls, path: str | Path, width_m: float, height_m: float, name: str | None = None,
                  plane_offset_m: float = 0.0) -> PlanarTarget:
        """A user's photograph of a plane; errors name the file."""
        path = Path(path)
        if not path.is_file():
            raise UserError(f"{path}: reference image not found")
        image = read_rgb(path)
        try:
            width_m, height_m, plane_offset_m = float(width_m), float(height_m), float(plane_offset_m)
        except (TypeError, ValueError):
            raise UserError(f"{path}: the plane size and offset must be numbers in metres") from None
        problem = _target_problem(image, width_m, height_m, plane_offset_m)
        if problem:
            raise UserError(f"{path}: {problem}")
        return cls(name or path.stem, image, width_m, height_m, plane_offset_m)

    @classmethod
    def for_object(cls, name: str) -> PlanarTarget:
        """The cover of a shipped book model ("sticker_book", "cartoon_book")."""
        if name not in COVER_SIZES:
            raise UserError(f"no planar target for '{name}'; known: {', '.join(sorted(COVER_SIZES))}")
        width, height = COVER_SIZES[name]
        return cls.from_file(sdf_root() / "textures" / cover_texture(name), width, height, name, COVER_LIFT)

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
    min_inliers: int = 12  # homography inliers among ratio-tested matches that make a pose credible by themselves
    ransac_threshold_px: float = 3.0
    ransac_iterations: int = 2000
    reference_sizes_px: tuple[int, ...] = (320, 160)  # long side of each reference scale
    reference_tilts_deg: tuple[float, ...] = (0.0, 45.0, 65.0)  # simulated tilts of the reference
    reference_directions: int = 4  # tilt directions in [0, 180) deg per non-zero tilt
    max_reference_keypoints: int = 400  # per simulated view
    max_frame_keypoints: int = 400
    neighbours: int = 5  # searched per frame feature, for the ratio test's distinct rival
    flann_checks: int = 16  # leaves FLANN visits per search (speed against recall)
    index_seed: int = 0  # of FLANN's randomised trees (hash tables for ORB): the same in every process
    roi_max_px: int = 176  # crops are scaled down to at most this long side (SIFT upsamples 2x itself)
    roi_min_px: int = 0  # and up to at least this one (ORB has no upsampled octave: see orb())
    max_candidates: int = 3  # textured blobs tried before the whole frame
    contrast_clip: float = 4.0  # CLAHE clip limit of the local contrast equalisation
    dim_contrast_clip: float = 16.0  # a stronger one, retried on the strongest blob for dim covers (0: none)
    full_frame_px: int = 320  # the whole frame, scaled to this long side, is the last resort (0: none)
    min_quad_area_px: float = 400.0
    size_tolerance: float = 0.2  # relative error allowed in the cover's sides measured on the depth plane
    min_depth_fraction: float = 0.3  # of the pixels inside the quadrilateral
    sift_contrast: float = 0.03  # SIFT's contrast threshold in the first pass
    # The rescue pass (SIFT only; see the module docstring), run on the strongest candidate when the first pass
    # finds no pose there. Its crop is enlarged or reduced to rescue_px; a homography seeded by min_seed_inliers
    # gathers the reference features it maps within guided_radius_px of a frame feature (guided matching). A pose
    # that the ratio-tested matches alone do not support (fewer than min_inliers) needs min_verified_inliers and
    # the cover's image, rectified by the homography, must correlate with the reference by min_appearance.
    rescue: bool = True
    rescue_px: int = 240
    rescue_trim: float = 0.14  # of the crop's long side, off each margin (the candidate map's blur and padding)
    rescue_contrast: float = 0.015
    rescue_ratio: float = 0.85
    exposure_knee: float = 16.0  # grey level where the log curve turns (smaller: dark covers lifted more; 0: none)
    guided_radius_px: float = 5.0
    guided_ratio: float = 0.85
    min_seed_inliers: int = 6
    min_verified_inliers: int = 8
    min_appearance: float = 0.6
    threads: int | None = None  # cv2.setNumThreads during a call (None: OpenCV's, by default all cores)

    @classmethod
    def orb(cls, **overrides) -> HomographyConfig:
        """ORB features (binary, LSH matching): crops enlarged to 320 px, as ORB has no upsampled octave."""
        return cls(**{"feature": "orb", "roi_max_px": 320, "roi_min_px": 320, "full_frame_px": 640, **overrides})


@dataclass(frozen=True)
class _Pass:
    """How one attempt detects and matches features in a crop."""

    detector: cv2.Feature2D
    min_px: int  # the crop's long side is scaled into [min_px, max_px]
    max_px: int
    equalise: Callable[[np.ndarray], np.ndarray]
    ratio: float
    rescue: bool  # seeds from fewer matches, guided matching and the appearance check


@dataclass
class _Features:
    xy: np.ndarray  # (N, 2) positions: plane metres (reference) or frame pixels (frame)
    descriptors: np.ndarray


def _flann_index(data: np.ndarray, params: dict, seed: int) -> cv2.flann_Index:
    """A FLANN index of ``data`` whose randomised trees (or hash tables) depend on ``seed`` alone: FLANN draws
    them from OpenCV's RNG (this thread's), which anything before it may have moved (a k-means, another index),
    so that RNG is seeded first (``cv2.setRNGSeed``)."""
    cv2.setRNGSeed(seed)
    return cv2.flann_Index(data, params)


class HomographyPoseEstimator:
    """Pose X_WO of a :class:`PlanarTarget` from an RGB-D frame; see the module docstring."""

    def __init__(self, target: PlanarTarget, config: HomographyConfig = HomographyConfig()):
        if config.feature not in ("sift", "orb"):
            raise UserError(f"unknown feature '{config.feature}'; known: orb, sift")
        self.target = target
        self.config = config
        # Local contrast equalisation, so a dim cover beside a bright background keeps its keypoints.
        self._equalise = cv2.createCLAHE(clipLimit=config.contrast_clip, tileGridSize=(4, 4)).apply
        self._equalise_dim = cv2.createCLAHE(clipLimit=config.dim_contrast_clip, tileGridSize=(4, 4)).apply
        rescue = config.rescue and config.feature == "sift"
        contrast = min(config.sift_contrast, config.rescue_contrast) if rescue else config.sift_contrast
        self._reference = self._reference_features(contrast)
        if len(self._reference.xy) < config.min_inliers:
            raise UserError(f"{target.name}: the reference image has too little texture "
                            f"({len(self._reference.xy)} features)")
        self._reference_gray = cv2.cvtColor(target.image, cv2.COLOR_RGB2GRAY)
        detector = self._detector(config.max_frame_keypoints, config.sift_contrast)
        self._first = _Pass(detector, config.roi_min_px, config.roi_max_px, self._equalise, config.ratio, False)
        self._dim = _Pass(detector, config.roi_min_px, config.roi_max_px, self._equalise_dim, config.ratio, False)
        self._whole = _Pass(detector, config.roi_min_px, config.full_frame_px, self._equalise, config.ratio, False)
        self._rescue: _Pass | None = None
        if rescue:
            exposure = _exposure_curve(config.exposure_knee)
            self._rescue = _Pass(self._detector(config.max_frame_keypoints, config.rescue_contrast), config.rescue_px,
                                 config.rescue_px, lambda crop: self._equalise(cv2.LUT(crop, exposure)),
                                 config.rescue_ratio, True)
            # The reference points on the plane, to find those a homography maps near a frame feature.
            self._plane_index = _flann_index(self._reference.xy.astype(np.float32), {"algorithm": 1, "trees": 1},
                                             config.index_seed)
        if config.feature == "sift":
            self._index = _flann_index(self._reference.descriptors, {"algorithm": 1, "trees": 4}, config.index_seed)
            self._search = {"checks": config.flann_checks}
        else:
            lsh = {"algorithm": 6, "table_number": 4, "key_size": 20, "multi_probe_level": 2}
            self._index = _flann_index(self._reference.descriptors, lsh, config.index_seed)
            self._search = {"checks": 2 * config.flann_checks}

    # ------------------------------------------------------------------------------------ reference

    def _detector(self, max_keypoints: int, contrast: float) -> cv2.Feature2D:
        if self.config.feature == "sift":
            return cv2.SIFT_create(nfeatures=max_keypoints, contrastThreshold=contrast)
        return cv2.ORB_create(nfeatures=max_keypoints, scaleFactor=_ORB_SCALE, nlevels=6, edgeThreshold=19,
                              patchSize=19, fastThreshold=12)

    def _keypoint_uv(self, keypoints: list[cv2.KeyPoint]) -> np.ndarray:
        """Keypoint positions (N, 2) in the pixel-centre convention. OpenCV's SIFT detects in a 2x upsampled
        image and halves the coordinates, which shifts them by +0.25 px; ORB scales a pyramid level's
        coordinates by its factor f, which shifts them by -0.5 (f - 1) px."""
        uv = np.array([k.pt for k in keypoints])
        if self.config.feature == "sift":
            return uv - 0.25
        f = _ORB_SCALE ** np.array([k.octave for k in keypoints], dtype=float)
        return uv + 0.5 * (f - 1.0)[:, None]

    def _reference_features(self, contrast: float) -> _Features:
        """Features of every simulated view, their positions mapped back onto the plane."""
        config = self.config
        detector = self._detector(config.max_reference_keypoints, contrast)
        gray = self._equalise(cv2.cvtColor(self.target.image, cv2.COLOR_RGB2GRAY))
        xy, descriptors = [], []
        for long_px in config.reference_sizes_px:
            scale = long_px / max(gray.shape)
            size = (max(8, round(gray.shape[1] * scale)), max(8, round(gray.shape[0] * scale)))
            base = cv2.resize(gray, size, interpolation=cv2.INTER_AREA)
            for view, mask, A_VB in _simulated_views(base, config.reference_tilts_deg, config.reference_directions):
                keypoints, d = detector.detectAndCompute(view, mask)
                if d is None or not keypoints:
                    continue
                uv_V = self._keypoint_uv(keypoints)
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
        if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] not in (3, 4):
            raise UserError(f"the colour image must be HxWx3 uint8 RGB (got {rgb.dtype} {rgb.shape})")
        if rgb.shape[:2] != expected or depth.shape[:2] != expected:
            raise UserError(f"image size {rgb.shape[1]}x{rgb.shape[0]} / depth {depth.shape[1]}x{depth.shape[0]} "
                            f"does not match the camera's {camera.width}x{camera.height}")
        if self.config.threads is None:
            return self._estimate(rgb, depth, camera)
        previous = cv2.getNumThreads()
        cv2.setNumThreads(self.config.threads)
        try:
            return self._estimate(rgb, depth, camera)
        finally:
            cv2.setNumThreads(previous)

    def _estimate(self, rgb: np.ndarray, depth: np.ndarray, camera: CameraModel) -> PoseEstimate:
        gray = cv2.cvtColor(np.ascontiguousarray(rgb[:, :, :3]), cv2.COLOR_RGB2GRAY)
        config = self.config
        rois = _candidate_rois(gray, config.max_candidates)
        attempts = [(roi, self._first) for roi in rois]
        if rois and self._rescue is not None:
            attempts.insert(1, (_rescue_roi(rois, config.rescue_trim), self._rescue))
        if rois and config.dim_contrast_clip > 0:
            attempts.append((rois[0], self._dim))
        if config.full_frame_px > 0 and gray.std() > 1.0:  # a blank frame has nothing to find
            attempts.append(((0, 0, gray.shape[1], gray.shape[0]), self._whole))
        best = PoseEstimate.invalid("no textured region in view", matches=0, inliers=0)
        retry = self._rescue is not None
        while attempts:
            roi, how = attempts.pop(0)
            estimate = self._estimate_in(gray, depth, camera, roi, how)
            if estimate.valid:
                return estimate
            if _progress(estimate) > _progress(best):
                best = estimate
            # Once: a hypothesis that reaches out of its crop (a cover split into several blobs, or only partly
            # textured) is searched again in a crop around it.
            hypothesis = estimate.details.get("hypothesis_uv")
            if retry and hypothesis is not None:
                around = _quad_roi(np.asarray(hypothesis), gray.shape)
                if around is not None and _coverage(roi, around) < 0.9:
                    attempts.insert(0, (around, self._rescue))
                    retry = False
        return best

    def _estimate_in(self, gray: np.ndarray, depth: np.ndarray, camera: CameraModel, roi: Roi,
                     how: _Pass) -> PoseEstimate:
        """Match, fit and check inside one crop of the frame."""
        config = self.config
        frame = self._frame_features(gray, roi, how)
        xy, uv, index, distance = self._match(frame, how.ratio)
        details = {"roi": list(roi), "matches": len(uv), "inliers": 0}
        seed = min(config.min_seed_inliers, config.min_inliers) if how.rescue else config.min_inliers
        if len(uv) < seed:
            return PoseEstimate.invalid(f"too few feature matches ({len(uv)} < {seed})", **details)
        H, inliers = self._fit(xy, uv)
        if H is None:
            return PoseEstimate.invalid("no homography fits the matches", **details)
        supported = inliers.sum() >= config.min_inliers  # by the ratio-tested matches alone
        corners_uv, problem = _warp_quad(H, self.target.corners_xy, config.min_quad_area_px)
        if not problem and inliers.sum() >= min(config.min_seed_inliers, config.min_inliers):
            details["hypothesis_uv"] = corners_uv.tolist()
            if how.rescue:
                g_xy, g_uv = self._guided(frame, index, distance, H)
                g_H, g_inliers = self._fit(g_xy, g_uv) if len(g_uv) >= seed else (None, None)
                if g_H is not None and g_inliers.sum() > inliers.sum():
                    H, inliers, xy, uv = g_H, g_inliers, g_xy, g_uv
                    details["matches"] = len(uv)
        details["inliers"] = int(inliers.sum())
        needed = config.min_inliers if supported else config.min_verified_inliers
        if details["inliers"] < needed:
            return PoseEstimate.invalid(f"too few homography inliers ({details['inliers']} < {needed})", **details)
        corners_uv, problem = _warp_quad(H, self.target.corners_xy, config.min_quad_area_px)
        if problem:
            return PoseEstimate.invalid(f"implausible cover quadrilateral: {problem}", **details)
        if not supported:
            details["appearance"] = round(self._appearance(gray, H, corners_uv), 3)
            if details["appearance"] < config.min_appearance:
                return PoseEstimate.invalid(f"the cover's image does not match the reference (correlation "
                                            f"{details['appearance']:.2f} < {config.min_appearance})", **details)
        details["corners_uv"] = corners_uv.tolist()
        plane, problem = _depth_plane(depth, camera, corners_uv, uv[inliers], config.min_depth_fraction)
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
        return PoseEstimate(valid=True, X_WO=camera.X_WC @ X_CO, quality=float(quality), details=details)

    def _fit(self, xy: np.ndarray, uv: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        """The homography H from the plane (metres) to the frame fitted to matches by MAGSAC, and its inliers."""
        config = self.config
        # USAC rejects minimal samples whose orientation flips; image rows run along -y of the plane.
        try:
            H, mask = cv2.findHomography(xy * np.float32([1, -1]), uv, cv2.USAC_MAGSAC, config.ransac_threshold_px,
                                         maxIters=config.ransac_iterations, confidence=0.999)
        except cv2.error:  # degenerate point sets
            H = None
        if H is None:
            return None, np.zeros(len(uv), bool)
        return H @ np.diag([1.0, -1.0, 1.0]), mask.ravel().astype(bool)

    def _frame_features(self, gray: np.ndarray, roi: Roi, how: _Pass) -> _Features:
        """Features of one crop, its long side scaled into [min_px, max_px]; positions in frame pixels."""
        x0, y0, x1, y1 = roi
        crop = gray[y0:y1, x0:x1]
        long_side = max(crop.shape)
        scale = min(how.max_px / long_side, max(1.0, how.min_px / long_side))
        if scale != 1.0:
            size = (max(1, round(crop.shape[1] * scale)), max(1, round(crop.shape[0] * scale)))
            crop = cv2.resize(crop, size, interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
        keypoints, descriptors = how.detector.detectAndCompute(how.equalise(crop), None)
        if descriptors is None or not keypoints:
            return _Features(np.zeros((0, 2)), self._reference.descriptors[:0])
        sx, sy = crop.shape[1] / (x1 - x0), crop.shape[0] / (y1 - y0)
        uv = self._keypoint_uv(keypoints)
        uv = np.column_stack([(uv[:, 0] + 0.5) / sx - 0.5 + x0, (uv[:, 1] + 0.5) / sy - 0.5 + y0])
        return _Features(uv, descriptors)

    def _match(self, frame: _Features, ratio: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Ratio-tested matches as (plane points (N, 2) m, frame pixels (N, 2)), float32; and the nearest
        neighbours of every frame feature (reference indices (M, k), descriptor distances (M, k))."""
        k = min(self.config.neighbours, len(self._reference.xy))
        if len(frame.xy) == 0 or k < 2:
            return np.zeros((0, 2), np.float32), np.zeros((0, 2), np.float32), np.zeros((0, 2), int), np.zeros((0, 2))
        index, distance = self._index.knnSearch(frame.descriptors, k, params=self._search)
        distance = np.sqrt(np.maximum(distance, 0)) if self.config.feature == "sift" else distance.astype(float)
        ref = self._reference.xy
        # The rival is the nearest neighbour farther than 2 % of the plane's diagonal from the best one.
        radius = 0.02 * np.hypot(self.target.width_m, self.target.height_m)
        apart = np.linalg.norm(ref[index[:, 1:]] - ref[index[:, :1]], axis=2) > radius
        first = np.argmax(apart, axis=1)
        rival = np.where(apart.any(axis=1), distance[np.arange(len(index)), first + 1], np.inf)
        keep = (index[:, 0] >= 0) & (distance[:, 0] < ratio * rival)
        return ref[index[keep, 0]].astype(np.float32), frame.xy[keep].astype(np.float32), index, distance

    def _guided(self, frame: _Features, index: np.ndarray, distance: np.ndarray,
                H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Matches guided by a homography H: for each frame feature, the nearest descriptor among the reference
        features that H maps within guided_radius_px of it, kept when it is nearer than guided_ratio times the
        nearest descriptor of the reference features mapped elsewhere (farther than two radii)."""
        config, ref = self.config, self._reference
        radius = config.guided_radius_px
        on_plane = _apply_homography(np.linalg.inv(H), frame.xy).astype(np.float32)
        k = min(32, len(ref.xy))
        near, _ = self._plane_index.knnSearch(on_plane, k, params={"checks": 64})
        near = near.astype(int)
        offset = _apply_homography(H, ref.xy[near.ravel()]).reshape(*near.shape, 2) - frame.xy[:, None]
        d = np.linalg.norm(ref.descriptors[near] - frame.descriptors[:, None], axis=2)
        d = np.where(np.linalg.norm(offset, axis=2) < radius, d, np.inf)
        best = np.argmin(d, axis=1)
        d_best = d[np.arange(len(d)), best]
        offset = _apply_homography(H, ref.xy[index.ravel()]).reshape(*index.shape, 2) - frame.xy[:, None]
        far = np.linalg.norm(offset, axis=2) > 2 * radius
        # When all k nearest descriptors are mapped near, the nearest one elsewhere is at least as far as the last.
        rival = np.where(far.any(axis=1), distance[np.arange(len(index)), np.argmax(far, axis=1)], distance[:, -1])
        keep = np.isfinite(d_best) & (d_best < config.guided_ratio * rival)
        return ref.xy[near[keep, best[keep]]].astype(np.float32), frame.xy[keep].astype(np.float32)

    def _appearance(self, gray: np.ndarray, H: np.ndarray, corners_uv: np.ndarray) -> float:
        """How well the frame, rectified by H at the cover's apparent size (24-48 px wide, blurred), correlates with
        the reference image after aligning the two by a small shift (ECC): near 1 for the cover itself whatever
        its lighting, low for a wrong homography; 0 when the shift exceeds 15 % of the width."""
        t = self.target
        area = abs(cv2.contourArea(corners_uv.astype(np.float32)))
        w = int(np.clip(np.sqrt(area * t.width_m / t.height_m), 24, 48))
        h = max(8, round(w * t.height_m / t.width_m))
        # Rectified pixel centres -> plane metres -> frame pixels.
        M = np.array([[t.width_m / w, 0, 0.5 * t.width_m / w - t.width_m / 2],
                      [0, -t.height_m / h, t.height_m / 2 - 0.5 * t.height_m / h], [0, 0, 1]])
        flags = cv2.WARP_INVERSE_MAP | cv2.INTER_LINEAR
        inside = cv2.warpPerspective(np.full(gray.shape, 255, np.uint8), H @ M, (w, h), flags=flags) == 255
        if inside.sum() < 0.5 * w * h:  # mostly outside the frame
            return 0.0
        sigma = w / 24
        rect = cv2.GaussianBlur(cv2.warpPerspective(gray, H @ M, (w, h), flags=flags).astype(np.float32), (0, 0), sigma)
        ref = cv2.resize(self._reference_gray, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32)
        ref = cv2.GaussianBlur(ref, (0, 0), sigma)
        shift = np.eye(2, 3, dtype=np.float32)
        try:
            score, shift = cv2.findTransformECC(ref, rect, shift, cv2.MOTION_TRANSLATION,
                                                (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 1e-4),
                                                inside.astype(np.uint8), 1)
        except cv2.error:  # the iteration diverged: the correlation without a shift
            a, b = rect[inside] - rect[inside].mean(), ref[inside] - ref[inside].mean()
            return float(a @ b / (np.sqrt((a @ a) * (b @ b)) + 1e-9))
        return float(score) if np.abs(shift[:, 2]).max() <= 0.15 * w else 0.0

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


def annotate(rgb: np.ndarray, estimate: PoseEstimate, camera: CameraModel, *, row: int = 0) -> np.ndarray:
    """A copy of ``rgb`` with the cover quadrilateral, the estimated frame and a status line (caption row ``row``)
    drawn on it."""
    out = np.ascontiguousarray(rgb[:, :, :3]).copy()
    corners = estimate.details.get("corners_uv")
    if corners is not None:
        draw_polygon(out, np.asarray(corners), (255, 255, 0) if estimate.valid else (255, 80, 80))
    if estimate.valid and estimate.X_WO is not None:
        draw_frame(out, camera, estimate.X_WO, length=0.06)
        text = (f"inliers {estimate.details.get('inliers', 0)}/{estimate.details.get('matches', 0)}"
                f"  quality {estimate.quality:.2f}")
        draw_text(out, text, row, colour=(255, 255, 0))
    else:
        draw_text(out, f"no pose: {estimate.reason}", row, colour=(255, 80, 80))
    return out


# ---------------------------------------------------------------------------------------- helpers


def _target_problem(image: np.ndarray, width_m: float, height_m: float, plane_offset_m: float) -> str:
    """'' for a usable planar target, else what is wrong with it."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        return f"the reference image must be HxWx3 uint8 RGB (got {image.dtype} {image.shape})"
    if min(image.shape[:2]) < 32:
        return f"the reference image is too small ({image.shape[1]}x{image.shape[0]} px)"
    if not (np.isfinite(width_m) and np.isfinite(height_m) and width_m > 0 and height_m > 0):
        return f"the plane size must be positive (got {width_m} x {height_m} m)"
    if not np.isfinite(plane_offset_m):
        return f"the plane offset must be finite (got {plane_offset_m} m)"
    return ""


def _exposure_curve(knee: float) -> np.ndarray:
    """A 256-entry lookup table: the log curve log(1 + g / knee), scaled to 0-255; identity for knee <= 0."""
    g = np.arange(256, dtype=float)
    if knee <= 0:
        return g.astype(np.uint8)
    return np.round(255.0 * np.log1p(g / knee) / np.log1p(255.0 / knee)).astype(np.uint8)


def _apply_homography(H: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Points (N, 2) mapped by the 3x3 homography H."""
    q = np.column_stack([p, np.ones(len(p))]) @ H.T
    return q[:, :2] / q[:, 2:]


def _quad_roi(quad: np.ndarray, shape: tuple[int, ...]) -> Roi | None:
    """A crop around a hypothesised cover quadrilateral (padded by 10 %); None when it lies mostly outside the frame."""
    h, w = shape[:2]
    low, high = quad.min(axis=0), quad.max(axis=0)
    pad = 4 + 0.1 * (high - low).max()
    x0, y0 = np.maximum(np.floor(low - pad), 0).astype(int)
    x1, y1 = np.minimum(np.ceil(high + pad), [w, h]).astype(int)
    if x1 - x0 < 16 or y1 - y0 < 16 or (x1 - x0) * (y1 - y0) < 0.5 * np.prod(high - low):
        return None
    return int(x0), int(y0), int(x1), int(y1)


def _rescue_roi(rois: list[Roi], trim: float) -> Roi:
    """The rescue pass's crop: the strongest candidate merged with the candidates overlapping it (one cover
    split into several blobs by smooth regions), its margins trimmed by ``trim`` of its long side."""
    x0, y0, x1, y1 = rois[0]
    for r in rois[1:]:
        if r[0] < x1 and r[2] > x0 and r[1] < y1 and r[3] > y0:
            x0, y0, x1, y1 = min(x0, r[0]), min(y0, r[1]), max(x1, r[2]), max(y1, r[3])
    m = int(trim * max(x1 - x0, y1 - y0))
    if m > 0 and min(x1 - x0, y1 - y0) > 2 * m + 16:
        x0, y0, x1, y1 = x0 + m, y0 + m, x1 - m, y1 - m
    return x0, y0, x1, y1


def _coverage(roi: Roi, other: Roi) -> float:
    """The fraction of crop ``other`` inside crop ``roi``."""
    dx = min(roi[2], other[2]) - max(roi[0], other[0])
    dy = min(roi[3], other[3]) - max(roi[1], other[1])
    return max(0, dx) * max(0, dy) / max(1, (other[2] - other[0]) * (other[3] - other[1]))


def _simulated_views(base: np.ndarray, tilts_deg: tuple[float, ...],
                     directions: int) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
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
    mask = (energy > _TEXTURE_THRESHOLD).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    # A blob's score is its textured area: energy clipped, so a few high-contrast corners don't dominate.
    scores = np.bincount(labels.ravel(), np.minimum(energy, 8 * _TEXTURE_THRESHOLD).ravel(), minlength=n)
    blobs = []
    for i in range(1, n):
        x, y, bw, bh, area = stats[i]
        if area < 12:
            continue
        pad = 2 + 0.1 * max(bw, bh)
        roi = (int(max(0, (x - pad) * _ENERGY_SCALE)), int(max(0, (y - pad) * _ENERGY_SCALE)),
               int(min(w, (x + bw + pad) * _ENERGY_SCALE)), int(min(h, (y + bh + pad) * _ENERGY_SCALE)))
        blobs.append((float(scores[i]), roi))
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


def _depth_plane(depth: np.ndarray, camera: CameraModel, corners_uv: np.ndarray, uv_cover: np.ndarray,
                 min_fraction: float) -> tuple[np.ndarray, str]:
    """The cover's plane (n, d) in C, n . p_C = d, |n| = 1, n towards the camera; or why there is none.

    Seeded by the depth at the inlier keypoints ``uv_cover`` (on the visible cover by construction, so an
    occluder in front of the cover cannot capture the fit), then refitted to the depth pixels inside the
    quadrilateral shrunk by 15 % (edge pixels mix with the background) that agree with the seed plane.
    """
    h, w = depth.shape
    cols, rows = np.clip(np.round(uv_cover).astype(int), 0, [w - 1, h - 1]).T
    seeds = _valid_points(depth, camera, cols, rows)
    if len(seeds) < 6:
        return np.zeros(4), f"no depth at the matched features ({len(seeds)} of {len(uv_cover)})"
    seed_plane, sigma = _fit_plane(seeds)
    centre = corners_uv.mean(axis=0)
    inner = centre + 0.85 * (corners_uv - centre)
    x0, y0 = np.maximum(np.floor(inner.min(axis=0)).astype(int), 0)
    x1, y1 = np.minimum(np.ceil(inner.max(axis=0)).astype(int) + 1, [w, h])
    mask = np.zeros((max(1, y1 - y0), max(1, x1 - x0)), np.uint8)
    cv2.fillConvexPoly(mask, np.round((inner - [x0, y0]) * 16).astype(np.int32), 1, cv2.LINE_8, 4)
    rows, cols = np.nonzero(mask)
    stride = max(1, len(rows) // 1200)
    p_C = _valid_points(depth, camera, cols[::stride] + x0, rows[::stride] + y0)
    on_plane = p_C[np.abs(p_C @ seed_plane[:3] - seed_plane[3]) < max(4.0 * sigma, 0.002)]
    needed = max(30, min_fraction * len(rows[::stride]))
    if len(on_plane) < needed:
        return np.zeros(4), (f"too little depth on the cover's plane ({len(on_plane)} of {len(rows[::stride])} "
                             "pixels: missing, occluded or not planar)")
    return _fit_plane(on_plane)[0], ""


def _valid_points(depth: np.ndarray, camera: CameraModel, cols: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """The pixels (cols, rows) that have a depth return, deprojected into C (N, 3)."""
    z = depth[rows, cols].astype(float)
    good = np.isfinite(z) & (z > 0)
    return camera.deproject_camera(np.column_stack([cols[good], rows[good]]), z[good])


def _fit_plane(p_C: np.ndarray, iterations: int = 4) -> tuple[np.ndarray, float]:
    """Plane (n, d) through points (N >= 3, 3) with 3-sigma (MAD) outlier rejection, n towards the camera;
    and the inliers' residual sigma (m)."""
    keep = np.ones(len(p_C), bool)
    for _ in range(iterations):
        centroid = p_C[keep].mean(axis=0)
        normal = np.linalg.eigh(np.cov(p_C[keep].T))[1][:, 0]
        residual = np.abs((p_C - centroid) @ normal)
        sigma = 1.4826 * float(np.median(residual[keep]))
        keep = residual < max(3.0 * sigma, 1e-4)
        if keep.sum() < 3:
            break
    if normal @ centroid > 0:
        normal = -normal
    return np.append(normal, normal @ centroid), sigma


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
