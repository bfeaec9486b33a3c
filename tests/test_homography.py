"""Homography-based planar pose estimation: exact synthetic views, rendered station views, honest refusals."""

import functools

import cv2
import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from drake_grasp.catalogue import BOOK_THICKNESS
from drake_grasp.commands.pose_scenes import sample_pose
from drake_grasp.errors import UserError
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.homography import HomographyConfig, HomographyPoseEstimator, PlanarTarget, annotate
from drake_grasp.poses import pose_error

X_WC = RigidTransform(RollPitchYaw(np.radians(-120), 0.0, np.radians(90)), [0.0, 0.0, 1.3])
CAMERA = CameraModel(640, 480, 577.3, 577.3, 319.5, 239.5, skew=0.4, X_WC=X_WC)


@functools.cache
def _estimator(name: str) -> HomographyPoseEstimator:
    return HomographyPoseEstimator(PlanarTarget.for_object(name))


def _synthetic_view(target: PlanarTarget, camera: CameraModel, X_CO: RigidTransform) -> tuple[np.ndarray, np.ndarray]:
    """The reference image warped exactly into the camera (over a grey floor 1.5 m away), and its depth."""
    R, p = X_CO.rotation().matrix(), X_CO.translation()
    p_CP = p + R[:, 2] * target.plane_offset_m  # the plane's centre in C
    h, w = target.image.shape[:2]
    # Reference pixel centres -> plane metres -> camera pixels.
    M = np.array([[target.width_m / w, 0, 0.5 * target.width_m / w - target.width_m / 2],
                  [0, -target.height_m / h, target.height_m / 2 - 0.5 * target.height_m / h], [0, 0, 1]])
    H = camera.K @ np.column_stack([R[:, 0], R[:, 1], p_CP]) @ M
    size = (camera.width, camera.height)
    rgb = cv2.warpPerspective(target.image, H, size, flags=cv2.INTER_AREA, borderValue=(90, 90, 90))
    inside = cv2.warpPerspective(np.full((h, w), 255, np.uint8), H, size, flags=cv2.INTER_NEAREST) > 0
    u, v = np.meshgrid(np.arange(camera.width), np.arange(camera.height))
    rays = camera.deproject_camera(np.column_stack([u.ravel(), v.ravel()]), 1.0)
    z = (R[:, 2] @ p_CP) / (rays @ R[:, 2])
    depth = np.where(inside.ravel(), z, 1.5).reshape(camera.height, camera.width).astype(np.float32)
    return rgb, depth


def _pose_C(depth: float, tilt_deg: float, turn_deg: float) -> RigidTransform:
    """O facing the camera at ``depth``, tilted about the image's x axis and turned about its normal."""
    R = RotationMatrix.MakeXRotation(np.pi + np.radians(tilt_deg)) @ RotationMatrix.MakeZRotation(np.radians(turn_deg))
    return RigidTransform(R, [0.03, -0.02, depth])


@pytest.mark.parametrize("pose", [(0.6, 0.0, 10.0), (0.9, 45.0, 130.0), (1.15, 55.0, -70.0)])
def test_exact_synthetic_views(pose):
    X_CO = _pose_C(*pose)
    target = PlanarTarget.for_object("sticker_book")
    rgb, depth = _synthetic_view(target, CAMERA, X_CO)
    estimate = _estimator("sticker_book").estimate(rgb, depth, CAMERA)
    assert estimate.valid, estimate.reason
    translation, angle = pose_error(estimate.X_WO, X_WC @ X_CO)
    assert translation < 0.001 and np.degrees(angle) < 0.3
    assert 0 < estimate.quality <= 1
    expected_uv, _ = CAMERA.project_camera(X_CO.multiply(
        np.column_stack([target.corners_xy, np.full(4, target.plane_offset_m)]).T).T)
    assert np.abs(np.asarray(estimate.details["corners_uv"]) - expected_uv).max() < 2.0
    assert estimate.details["inliers"] <= estimate.details["matches"]
    assert annotate(rgb, estimate, CAMERA).shape == rgb.shape


def test_user_registered_photo(tmp_path):
    """Any photo-like picture can be registered as a cover from a file."""
    rng = np.random.default_rng(7)
    photo = cv2.resize(rng.integers(0, 255, (12, 9, 3), dtype=np.uint8), (450, 600), interpolation=cv2.INTER_CUBIC)
    for _ in range(120):
        centre = (int(rng.integers(0, 450)), int(rng.integers(0, 600)))
        colour = tuple(int(c) for c in rng.integers(0, 255, 3))
        cv2.ellipse(photo, centre, (int(rng.integers(4, 40)), int(rng.integers(4, 40))), float(rng.uniform(0, 180)),
                    0, 360, colour, -1, cv2.LINE_AA)
    path = tmp_path / "poster.png"
    cv2.imwrite(str(path), cv2.cvtColor(photo, cv2.COLOR_RGB2BGR))
    target = PlanarTarget.from_file(path, 0.15, 0.20, plane_offset_m=0.002)
    assert target.name == "poster"
    X_CO = _pose_C(0.8, 35.0, 200.0)
    rgb, depth = _synthetic_view(target, CAMERA, X_CO)
    estimate = HomographyPoseEstimator(target).estimate(rgb, depth, CAMERA)
    assert estimate.valid, estimate.reason
    translation, angle = pose_error(estimate.X_WO, X_WC @ X_CO)
    assert translation < 0.001 and np.degrees(angle) < 0.3


def _photograph(seed: int) -> np.ndarray:
    """A photograph-like picture: smooth shading, soft-edged shapes, faint grain and a few thin strokes; few
    corners, so far and dim the first pass alone finds too few features on it."""
    rng = np.random.default_rng(seed)
    h, w = 450, 600
    image = cv2.resize(rng.uniform(30, 200, (3, 4, 3)), (w, h), interpolation=cv2.INTER_CUBIC)
    for _ in range(14):
        shape = np.zeros((h, w), np.float32)
        centre = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        axes = (int(rng.integers(15, 90)), int(rng.integers(15, 90)))
        cv2.ellipse(shape, centre, axes, float(rng.uniform(0, 180)), 0, 360, 1.0, -1, cv2.LINE_AA)
        shape = cv2.GaussianBlur(shape, (0, 0), float(rng.uniform(1, 6)))[..., None]
        image = image * (1 - shape) + shape * rng.uniform(20, 235, 3)
    image += 6 * cv2.GaussianBlur(rng.normal(0, 1, (h, w)).astype(np.float32), (0, 0), 1.5)[..., None]
    for _ in range(6):
        a, b = rng.integers(0, [w, h], size=(2, 2))
        cv2.line(image, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), tuple(float(c) for c in rng.uniform(0, 255, 3)),
                 1, cv2.LINE_AA)
    return np.clip(image, 0, 255).astype(np.uint8)


@functools.cache
def _photo_estimator(index_seed: int = 0) -> HomographyPoseEstimator:
    return HomographyPoseEstimator(PlanarTarget("photo", _photograph(1), 0.20, 0.15, plane_offset_m=0.002),
                                   HomographyConfig(index_seed=index_seed))


def _dim_view(target: PlanarTarget, X_CO: RigidTransform) -> tuple[np.ndarray, np.ndarray]:
    """The target in view under a quarter of the light (like the station's 'head_dim' camera)."""
    rgb, depth = _synthetic_view(target, CAMERA, X_CO)
    return (rgb * 0.25).astype(np.uint8), depth


@pytest.mark.parametrize("pose", [(1.1, 40.0, 30.0), (1.0, 50.0, 200.0), (0.9, 55.0, -60.0)])
def test_dim_far_photograph(pose):
    """A registered photograph, 0.9-1.1 m away, tilted and dim: found (by the rescue pass) and accurate, with
    any of FLANN's randomised trees (eight index seeds: the error is the method's, not one seed's luck; at
    0.9 m and 55 deg, 2 of 24 seeds come out 1.0-1.25 deg off)."""
    X_CO = _pose_C(*pose)
    rgb, depth = _dim_view(_photo_estimator().target, X_CO)
    errors = []
    for seed in range(8):
        estimate = _photo_estimator(seed).estimate(rgb, depth, CAMERA)
        assert estimate.valid, f"index seed {seed}: {estimate.reason}"
        translation, angle = pose_error(estimate.X_WO, X_WC @ X_CO)
        errors.append((translation, np.degrees(angle)))
    translation, degrees = np.array(errors).T
    assert np.median(translation) < 0.001 and np.median(degrees) < 0.5
    assert translation.max() < 0.002 and degrees.max() < 1.5


def test_an_estimate_is_the_same_whatever_ran_before():
    """FLANN's trees come from OpenCV's RNG, which other code moves (k-means seeds it): an estimator built after
    that still finds the same pose (trials in a worker process and in the main one agree)."""
    X_CO = _pose_C(0.9, 55.0, -60.0)
    rgb, depth = _dim_view(_photo_estimator().target, X_CO)
    poses = []
    for moved in (0, 12345):
        cv2.setRNGSeed(moved)
        cv2.flann_Index(np.random.default_rng(moved).normal(size=(50, 4)).astype(np.float32), {"algorithm": 1})
        estimator = HomographyPoseEstimator(_photo_estimator().target)
        poses.append(estimator.estimate(rgb, depth, CAMERA).X_WO.GetAsMatrix4())
    np.testing.assert_array_equal(poses[0], poses[1])


def test_dim_photograph_not_taken_for_another():
    """Another photograph in the same dim views is not taken for the registered one."""
    other = PlanarTarget("other", _photograph(2), 0.20, 0.15, plane_offset_m=0.002)
    for pose in [(1.1, 40.0, 30.0), (1.0, 50.0, 200.0), (0.7, 20.0, 100.0)]:
        rgb, depth = _dim_view(other, _pose_C(*pose))
        estimate = _photo_estimator().estimate(rgb, depth, CAMERA)
        assert not estimate.valid and estimate.reason


def test_refuses_black_and_empty_frames_and_missing_depth():
    estimator = _estimator("cartoon_book")
    depth = np.full((480, 640), 1.2, np.float32)
    black = estimator.estimate(np.zeros((480, 640, 3), np.uint8), depth, CAMERA)
    assert not black.valid and black.reason and black.X_WO is None
    rng = np.random.default_rng(3)
    smooth = cv2.resize(rng.integers(60, 200, (6, 8, 3), dtype=np.uint8), (640, 480), interpolation=cv2.INTER_CUBIC)
    empty = estimator.estimate(smooth, depth, CAMERA)
    assert not empty.valid and empty.reason
    noise = estimator.estimate(rng.integers(0, 256, (480, 640, 3), dtype=np.uint8), depth, CAMERA)
    assert not noise.valid and noise.reason
    assert annotate(smooth, empty, CAMERA).shape == smooth.shape
    # The cover in full view, but no depth return anywhere.
    rgb, _ = _synthetic_view(PlanarTarget.for_object("cartoon_book"), CAMERA, _pose_C(0.7, 20.0, 40.0))
    blind = estimator.estimate(rgb, np.full((480, 640), np.nan, np.float32), CAMERA)
    assert not blind.valid and "depth" in blind.reason


def test_rendered_station_views(shipped_station):
    station = shipped_station("pr2_workspace")
    context = station.diagram.CreateDefaultContext()
    station.initialize(context)
    plant, plant_context = station.plant, station.plant_context(context)
    rng = np.random.default_rng(20240)
    for book, light in (("sticker_book", "head"), ("cartoon_book", "head_side")):
        target = PlanarTarget.for_object(book)
        body = plant.GetBodyByName("body", plant.GetModelInstanceByName(book))
        camera = station.camera_model(light, context)
        parked = body.EvalPoseInWorld(plant_context)
        half = np.array([target.width_m / 2, target.height_m / 2, BOOK_THICKNESS[book] / 2])
        for _ in range(2):
            X_WO = sample_pose(rng, camera, half, planar=True)
            plant.SetFreeBodyPose(plant_context, body, X_WO)
            images = station.render(light, context)
            estimate = _estimator(book).estimate(images["rgb"], images["depth"], camera)
            assert estimate.valid, estimate.reason
            translation, angle = pose_error(estimate.X_WO, X_WO)
            assert translation < 0.005 and np.degrees(angle) < 2.0
        plant.SetFreeBodyPose(plant_context, body, parked)  # out of view again, before the next book


def test_planar_target_errors(tmp_path):
    with pytest.raises(UserError, match="missing.png"):
        PlanarTarget.from_file(tmp_path / "missing.png", 0.2, 0.3)
    text = tmp_path / "notes.png"
    text.write_text("not an image")
    with pytest.raises(UserError, match="notes.png"):
        PlanarTarget.from_file(text, 0.2, 0.3)
    image = tmp_path / "cover.png"
    cv2.imwrite(str(image), np.full((64, 64, 3), 128, np.uint8))
    for width, height in ((0.0, 0.3), (0.2, -1.0), (float("nan"), 0.3)):
        with pytest.raises(UserError, match="cover.png"):
            PlanarTarget.from_file(image, width, height)
    with pytest.raises(UserError, match="sticker_book"):
        PlanarTarget.for_object("dictionary")
    with pytest.raises(UserError, match="too little texture"):
        HomographyPoseEstimator(PlanarTarget.from_file(image, 0.2, 0.3))
