"""Camera calibration by Zhang's method (Z. Zhang, "A flexible new technique for camera calibration", PAMI 2000),
as pose-class's paper calibrates its camera and grasp-rectangle its overhead one.

A checkerboard of known squares is seen in several poses; OpenCV finds its inner corners
(``findChessboardCornersSB``, else ``findChessboardCorners`` refined by ``cornerSubPix``) and ``calibrateCamera`` fits the intrinsics (focal
lengths, principal point, radial and tangential distortion) to all views. The extrinsics come from one more
view of a board lying at a known pose X_WB (on the table): ``solvePnP`` gives X_CB, so X_WC = X_WB X_CB^-1.

The board's inner-corner grid is ``columns x rows``; with an odd number of squares one way and an even number
the other, its top-left and bottom-right squares differ in colour, so a view tells which way round the board
is (:func:`find_corners` puts the corners in the board's own order, which ``solvePnP`` needs).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import yaml
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RotationMatrix

from drake_grasp.errors import UserError
from drake_grasp.perception.camera import CameraModel

SUPPORT_FILE = "table.json"  # beside a calibration's camera.yaml: the support's pose as that camera measured it
ENCODERS_FILE = "encoders.yaml"  # beside it after a hand-eye calibration: the robot's encoder offsets it measured
_SUBPIX = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 1e-4)


@dataclass(frozen=True)
class Checkerboard:
    """Inner corners ``columns`` x ``rows``, squares of ``square`` metres, a white margin of ``margin`` squares.

    Board frame B: its centre, +x along the columns (image right), +y towards the image's top row, +z out of the
    printed face (the cover frame of :func:`drake_grasp.assets.objects.planar_object`)."""

    columns: int = 9
    rows: int = 6
    square: float = 0.03
    margin: int = 1
    pixels_per_square: int = 64

    def __post_init__(self) -> None:
        if (self.columns + self.rows) % 2 == 0:
            raise ValueError("a checkerboard needs an odd number of squares one way and an even number the other "
                             f"(inner corners {self.columns} x {self.rows})")

    @property
    def squares(self) -> tuple[int, int]:
        return self.columns + 1 + 2 * self.margin, self.rows + 1 + 2 * self.margin

    @property
    def size(self) -> tuple[float, float]:
        """Width and height (m), margin included."""
        return self.squares[0] * self.square, self.squares[1] * self.square

    def image(self) -> np.ndarray:
        """The printed board (HxWx3 uint8): black squares, the top-left one black, on white."""
        columns, rows = self.squares
        p = self.pixels_per_square
        image = np.full((rows * p, columns * p, 3), 255, np.uint8)
        for j in range(self.margin, rows - self.margin):
            for i in range(self.margin, columns - self.margin):
                if (i + j) % 2 == 0:
                    image[j * p:(j + 1) * p, i * p:(i + 1) * p] = 0
        return image

    def outline_B(self, lift: float = 0.0) -> np.ndarray:
        """(4, 3) the board's outer corners in B, ``lift`` above the face's plane."""
        width, height = self.size
        return np.array([[sx * width / 2, sy * height / 2, lift] for sx in (-1, 1) for sy in (-1, 1)])

    def corners_B(self, lift: float = 0.0) -> np.ndarray:
        """(columns * rows, 3) inner corners in B, row by row from the top-left, ``lift`` above the face's plane."""
        width, height = self.size
        i, j = np.meshgrid(np.arange(self.columns), np.arange(self.rows))
        x = -width / 2 + (self.margin + 1 + i.ravel()) * self.square
        y = height / 2 - (self.margin + 1 + j.ravel()) * self.square
        return np.column_stack([x, y, np.full(x.size, lift)])


def find_corners(rgb: np.ndarray, board: Checkerboard) -> np.ndarray | None:
    """The board's inner corners in the image (N, 2), in :meth:`Checkerboard.corners_B`'s order, or None."""
    gray = cv2.cvtColor(np.ascontiguousarray(rgb[:, :, :3]), cv2.COLOR_RGB2GRAY)
    pattern = (board.columns, board.rows)
    # The sector-based detector first: on a rendered (aliased) board its corners are 2-4x nearer the truth than
    # cornerSubPix's saddle fit; the classic detector when it finds nothing.
    found, corners = cv2.findChessboardCornersSB(gray, pattern, cv2.CALIB_CB_ACCURACY | cv2.CALIB_CB_NORMALIZE_IMAGE)
    if found:
        corners = corners.reshape(-1, 2).astype(np.float64)
    else:
        found, corners = cv2.findChessboardCorners(gray, pattern,
                                                   cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE)
        if not found:
            return None
        corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), _SUBPIX).reshape(-1, 2).astype(np.float64)
    grid = corners.reshape(board.rows, board.columns, 2)
    along, down = grid[0, 1] - grid[0, 0], grid[1, 0] - grid[0, 0]

    def shade(p: np.ndarray) -> int:
        u, v = np.clip(np.rint(p).astype(int), 0, [gray.shape[1] - 1, gray.shape[0] - 1])
        return int(gray[v, u])

    # Of the squares at the first corner, the one diagonally outwards is black on this board (the top-left one)
    # and its neighbour along the first row white; the other way round, OpenCV started at the far end.
    if shade(grid[0, 0] - 0.5 * along - 0.5 * down) > shade(grid[0, 0] + 0.5 * along - 0.5 * down):
        corners = corners[::-1].copy()
    return corners


@dataclass
class Intrinsics:
    fx: float
    fy: float
    cx: float
    cy: float
    skew: float = 0.0
    distortion: list[float] = field(default_factory=list)  # k1, k2, p1, p2, k3 (OpenCV's order)
    reprojection_rms_px: float = float("nan")
    views: int = 0

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, self.skew, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


# Radial distortion k1, k2 fitted; tangential distortion and k3 held at zero (with a distortion-free camera and
# views that do not reach the image corners, freeing them trades principal-point accuracy for nothing).
CALIBRATION_FLAGS = cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K3
OUTLIER_VIEW = 2.5  # a view whose reprojection RMS passes this many times the median is dropped, and the fit redone


def calibrate_intrinsics(views: list[np.ndarray], board: Checkerboard, image_size: tuple[int, int],
                         flags: int = CALIBRATION_FLAGS) -> Intrinsics:
    """Zhang's calibration from the corners found in ``views`` (each (N, 2)) of ``board``; ``image_size`` is
    (width, height). Needs at least 3 views (15 or more for a good fit). Views whose corners reproject much
    worse than the others' (a misdetected corner) are dropped once and the fit redone."""
    if len(views) < 3:
        raise ValueError(f"calibration needs at least 3 views of the board, got {len(views)}")
    corners_B = board.corners_B().astype(np.float32)
    for k, view in enumerate(views):
        view = np.asarray(view)
        if view.shape != (len(corners_B), 2) or not np.all(np.isfinite(view)):
            raise ValueError(f"view {k}: the board's {len(corners_B)} corners as finite (u, v) pixels are needed "
                             f"(got an array of shape {view.shape})")
        if np.any(view < -0.5) or np.any(view > np.asarray(image_size) - 0.5):
            raise ValueError(f"view {k}: corners outside the {image_size[0]}x{image_size[1]} image")
        if np.ptp(view, axis=0).min() < 1.0:
            raise ValueError(f"view {k}: the corners lie on one line or point, not a board")

    def fit(subset: list[np.ndarray]):
        image_points = [v.astype(np.float32).reshape(-1, 1, 2) for v in subset]
        try:
            return cv2.calibrateCamera([corners_B] * len(subset), image_points, image_size, None, None, flags=flags)
        except cv2.error as e:
            raise ValueError(f"the views do not determine a calibration ({str(e).strip().splitlines()[-1]})") from None

    rms, K, distortion, rvecs, tvecs = fit(views)
    per_view = np.array([np.sqrt(np.mean(np.sum((cv2.projectPoints(corners_B, r, t, K, distortion)[0].reshape(-1, 2)
                                                 - v) ** 2, axis=1))) for v, r, t in zip(views, rvecs, tvecs)])
    kept = [v for v, e in zip(views, per_view) if e <= OUTLIER_VIEW * np.median(per_view)]
    if 3 <= len(kept) < len(views):
        rms, K, distortion, _, _ = fit(kept)
    else:
        kept = views
    return Intrinsics(float(K[0, 0]), float(K[1, 1]), float(K[0, 2]), float(K[1, 2]), float(K[0, 1]),
                      [float(d) for d in distortion.ravel()], float(rms), len(kept))


def board_pose_in_camera(corners: np.ndarray, board: Checkerboard, intrinsics: Intrinsics, lift: float = 0.0
                         ) -> RigidTransform:
    """X_CB of a board whose corners were found at ``corners`` (PnP with the calibrated intrinsics)."""
    ok, rvec, tvec = cv2.solvePnP(board.corners_B(lift).astype(np.float64), corners.astype(np.float64),
                                  intrinsics.K, np.asarray(intrinsics.distortion, float), flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        raise ValueError("solvePnP found no board pose")
    R, _ = cv2.Rodrigues(rvec)
    return RigidTransform(RotationMatrix(R), tvec.ravel())


def calibrated_camera(intrinsics: Intrinsics, width: int, height: int, X_WB: RigidTransform, X_CB: RigidTransform,
                      *, mount_frame: str | None = None, X_MC: RigidTransform | None = None) -> CameraModel:
    """The camera model ``perceive --camera`` reads: the calibrated pinhole and X_WC = X_WB X_CB^-1 (and, for a
    camera a robot's joints move, its pose X_MC in the body ``mount_frame`` it hangs from)."""
    return CameraModel(width, height, intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy, intrinsics.skew,
                       X_WB @ X_CB.inverse(), mount_frame, X_MC)


def mean_pose(poses: list[RigidTransform]) -> RigidTransform:
    """The mean of nearby poses: the mean translation and the normalised mean of their (aligned) quaternions."""
    quaternions = np.array([X.rotation().ToQuaternion().wxyz() for X in poses])
    quaternions *= np.sign(quaternions @ quaternions[0])[:, None]  # q and -q are the same rotation
    mean = quaternions.mean(axis=0)
    return RigidTransform(RotationMatrix(Quaternion(mean / np.linalg.norm(mean))),
                          np.mean([X.translation() for X in poses], axis=0))


@dataclass
class HandEye:
    """An eye-to-hand calibration: the camera fixed in frame R (the world, or the body it is mounted on), the
    board fixed in each gripper's frame G (one pose a grip), and the encoders' offsets the fit found."""

    X_RC: RigidTransform
    X_GB: list[RigidTransform]  # by grip (see solve_hand_eye's ``grips``)
    offsets: np.ndarray
    reprojection_rms_px: float
    views: int  # the views the fit kept
    views_dropped: int = 0  # views whose corners reprojected far worse than the others' (a misdetected board)


def _pose_vector(X: RigidTransform) -> np.ndarray:
    return np.concatenate([cv2.Rodrigues(X.rotation().matrix())[0].ravel(), X.translation()])


def _vector_pose(x: np.ndarray) -> RigidTransform:
    return RigidTransform(RotationMatrix(cv2.Rodrigues(np.asarray(x[:3], float))[0]), x[3:6])


PRIOR_PX = 0.2  # px: the weight of an offset of one prior standard deviation, as a corner's error
OUTLIER_VIEW_PX = 1.0  # px: a view is dropped only past this RMS as well as OUTLIER_VIEW times the median


def solve_hand_eye(kinematics: Callable[[np.ndarray], list[RigidTransform]], corners: list[np.ndarray],
                   board: Checkerboard, intrinsics: Intrinsics, *, offset_sigma: np.ndarray,
                   grips: Sequence[int] | None = None, lift: float = 0.0, iterations: int = 40) -> HandEye:
    """X_RC, X_GB and the encoders' offsets from views of a board carried by a gripper before a camera fixed in
    R: ``kinematics(offsets)`` gives the gripper's pose X_RG at each view from the robot's encoders, each
    corrected by ``offsets`` (rad or m, one per joint of ``offset_sigma``, their prior standard deviations), and
    ``corners`` the board's corners found in each view. ``grips`` numbers, for each view, the grip the board is
    in (0, 1, ...: a robot showing it with each arm in turn; all 0 by default): each grip has its own X_GB.

    Park and Martin's closed form (``cv2.calibrateHandEye`` on X_GR and X_CB, the eye-to-hand arrangement, over
    the first grip's views) from the encoders as read starts a Levenberg-Marquardt fit of the transforms and the
    offsets to every corner's reprojection, X_CB_i = X_RC^-1 X_RG_i(offsets) X_GB(grip i), with a Gaussian prior
    on the offsets (a robot's kinematic calibration); views that then reproject far worse than the others
    (OUTLIER_VIEW times the median and OUTLIER_VIEW_PX) are dropped once and the fit redone. Needs 3 or more
    views of the first grip with the gripper turned about two axes, and one of each other grip."""
    offset_sigma = np.asarray(offset_sigma, float)
    X_RG = kinematics(np.zeros(len(offset_sigma)))
    grips_ = np.zeros(len(corners), int) if grips is None else np.asarray(grips, int)
    if len(X_RG) != len(corners) or len(grips_) != len(corners) or np.sum(grips_ == 0) < 3:
        raise ValueError(f"hand-eye calibration needs 3 or more views of the first grip with a gripper pose and a "
                         f"grip each (got {len(X_RG)} poses, {len(corners)} views, {len(grips_)} grips)")
    if set(grips_) != set(range(grips_.max() + 1)):
        raise ValueError(f"hand-eye calibration: grips must number 0 to {grips_.max()}, each with a view")
    keep = np.ones(len(corners), bool)
    x, per_view = _fit_hand_eye(kinematics, corners, grips_, keep, board, intrinsics, offset_sigma, lift, iterations)
    worse = per_view > max(OUTLIER_VIEW * float(np.median(per_view)), OUTLIER_VIEW_PX)
    if worse.any() and np.sum(~worse & (grips_ == 0)) >= 3 and set(grips_[~worse]) == set(grips_):
        keep = ~worse
        x, per_view = _fit_hand_eye(kinematics, corners, grips_, keep, board, intrinsics, offset_sigma, lift,
                                    iterations)
    rms = float(np.sqrt(np.mean(per_view[keep] ** 2)))
    X_RC, X_GB, offsets = _unpack(x, int(grips_.max()) + 1)
    return HandEye(X_RC, X_GB, offsets.copy(), rms, int(keep.sum()), int((~keep).sum()))


def _unpack(x: np.ndarray, grips: int) -> tuple[RigidTransform, list[RigidTransform], np.ndarray]:
    """The hand-eye fit's parameters: X_RC, each of the ``grips`` X_GB (rotation vector and translation each),
    then the encoders' offsets."""
    poses = [_vector_pose(x[6 * k:6 * k + 6]) for k in range(1 + grips)]
    return poses[0], poses[1:], x[6 * (1 + grips):]


def _fit_hand_eye(kinematics: Callable[[np.ndarray], list[RigidTransform]], corners: list[np.ndarray],
                  grips: np.ndarray, keep: np.ndarray, board: Checkerboard, intrinsics: Intrinsics,
                  offset_sigma: np.ndarray, lift: float, iterations: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`solve_hand_eye`'s fit on the views ``keep`` marks: the parameters (:func:`_unpack`) and every
    view's reprojection RMS (px) under them."""
    X_RG = kinematics(np.zeros(len(offset_sigma)))
    # The offsets kinematics was last given and its poses: the Jacobian's columns for X_RC and X_GB leave the
    # offsets as they are, so the arm's forward kinematics is not redone for them.
    last: list = [np.zeros(len(offset_sigma)), X_RG]

    def gripper_poses(offsets: np.ndarray) -> list[RigidTransform]:
        if not np.array_equal(offsets, last[0]):
            last[:] = [offsets.copy(), kinematics(offsets)]
        return last[1]

    X_CB = [board_pose_in_camera(c, board, intrinsics, lift) if k else None for c, k in zip(corners, keep)]
    first = [i for i in range(len(corners)) if keep[i] and grips[i] == 0]
    X_GR = [X.inverse() for X in X_RG]
    R_RC, t_RC = cv2.calibrateHandEye([X_GR[i].rotation().matrix() for i in first], [X_GR[i].translation() for i in first],
                                      [X_CB[i].rotation().matrix() for i in first], [X_CB[i].translation() for i in first],
                                      method=cv2.CALIB_HAND_EYE_PARK)
    X_RC = RigidTransform(RotationMatrix(R_RC), t_RC.ravel())
    count = int(grips.max()) + 1
    X_GB = [mean_pose([X_GR[i] @ X_RC @ X_CB[i] for i in range(len(corners)) if keep[i] and grips[i] == k])
            for k in range(count)]
    corners_B = board.corners_B(lift)
    distortion = np.asarray(intrinsics.distortion, float)

    def errors(x: np.ndarray) -> np.ndarray:
        """(views, corners, 2) every view's reprojection error."""
        X_RC_, X_GB_, offsets = _unpack(x, count)
        X_CR = X_RC_.inverse()
        out = []
        for X, c, grip in zip(gripper_poses(offsets), corners, grips):
            X_CB_i = X_CR @ X @ X_GB_[grip]
            uv, _ = cv2.projectPoints(corners_B, _pose_vector(X_CB_i)[:3], X_CB_i.translation(), intrinsics.K,
                                      distortion)
            out.append(uv.reshape(-1, 2) - c)
        return np.array(out)

    def residual(x: np.ndarray) -> np.ndarray:
        return np.concatenate([errors(x)[keep].ravel(), PRIOR_PX * _unpack(x, count)[2] / offset_sigma])

    x = np.concatenate([_pose_vector(X_RC), *(_pose_vector(X) for X in X_GB), np.zeros(len(offset_sigma))])
    steps = np.concatenate([[1e-6] * 3, [1e-7] * 3] * (1 + count) + [1e-3 * offset_sigma])
    r, damping = residual(x), 1e-3
    for _ in range(iterations):
        J = np.empty((r.size, x.size))
        for k in range(x.size):
            dx = np.zeros_like(x)
            dx[k] = steps[k]
            J[:, k] = (residual(x + dx) - r) / steps[k]
        H, g = J.T @ J, J.T @ r
        improved = False
        while damping < 1e8:
            candidate = x - np.linalg.solve(H + damping * np.diag(np.diag(H)), g)
            r_new = residual(candidate)
            if r_new @ r_new < r @ r:
                improved = (r @ r - r_new @ r_new) > 1e-10 * (r @ r)
                x, r, damping = candidate, r_new, max(damping / 10, 1e-9)
                break
            damping *= 10
        if not improved:
            break
    return x, np.sqrt(np.mean(np.sum(errors(x) ** 2, axis=2), axis=1))


def support_of(camera_file: str | Path) -> RigidTransform:
    """X_WT of the support measured by the calibration that wrote ``camera_file``: its ``table.json`` beside it."""
    return read_support(Path(camera_file).with_name(SUPPORT_FILE))


def encoder_calibration_of(camera_file: str | Path) -> dict[str, float]:
    """The encoder offsets (joint name to rad or m) the hand-eye calibration that wrote ``camera_file`` measured:
    its ``encoders.yaml`` beside it (a driver's ``encoder_calibration``)."""
    path = Path(camera_file).with_name(ENCODERS_FILE)
    try:
        offsets = yaml.safe_load(path.read_text())["encoder_calibration"]
        return {str(name): float(value) for name, value in offsets.items()}
    except OSError as error:
        raise UserError(f"{path}: cannot read the robot's encoder calibration ({error.strerror}); `drake-grasp "
                        "calibrate` with a hand-eye calibration writes it beside camera.yaml") from None
    except (yaml.YAMLError, KeyError, TypeError, ValueError, AttributeError) as error:
        raise UserError(f"{path}: not an encoder calibration: field 'encoder_calibration' must map joint names to "
                        f"numbers ({error})") from None


def read_support(path: str | Path) -> RigidTransform:
    """X_WT of the support (a table's top) as a calibration measured it (``calibrate``'s ``table.json``)."""
    try:
        return RigidTransform(np.asarray(json.loads(Path(path).read_text())["X_WT"], float))
    except OSError as error:
        raise UserError(f"{path}: cannot read the measured table ({error.strerror}); `drake-grasp calibrate` writes "
                        "it beside camera.yaml") from None
    except (ValueError, KeyError, TypeError, RuntimeError) as error:
        raise UserError(f"{path}: not a measured table: field 'X_WT' must be a 4x4 rigid transform ({error})") from None
