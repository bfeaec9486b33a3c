"""Zhang calibration: the board, its corners in the board's own order, and a rendered calibration."""

import json

import numpy as np
import pytest

from drake_grasp.cli.main import main
from drake_grasp.perception.calibration import Checkerboard, find_corners, mean_pose
from drake_grasp.perception.camera import CameraModel


def test_the_board_tells_which_way_round_it_is():
    board = Checkerboard()
    image = board.image()
    p = board.pixels_per_square
    assert image[board.margin * p + 1, board.margin * p + 1].max() == 0  # the top-left square black
    corners = find_corners(image, board)
    assert corners is not None and corners.shape == (board.columns * board.rows, 2)
    first = np.array([(board.margin + 1) * p, (board.margin + 1) * p]) - 0.5  # OpenCV's pixel centres
    assert np.linalg.norm(corners[0] - first) < 1.0  # the first corner at the board's top-left, as corners_B
    flipped = find_corners(np.ascontiguousarray(image[::-1, ::-1]), board)
    h, w = image.shape[:2]
    assert np.linalg.norm(flipped[0] - (np.array([w - 1, h - 1]) - first)) < 1.0  # turned over: still its first
    with pytest.raises(ValueError, match="odd number"):
        Checkerboard(columns=8, rows=6)


def test_mean_pose_of_nearby_poses():
    from pydrake.math import RigidTransform, RollPitchYaw

    poses = [RigidTransform(RollPitchYaw(0.0, 0.0, a), [a, 0.0, 1.0]) for a in (-0.01, 0.0, 0.01)]
    mean = mean_pose(poses)
    assert np.allclose(mean.translation(), [0.0, 0.0, 1.0])
    assert np.allclose(mean.rotation().matrix(), np.eye(3), atol=1e-9)


def _arm_poses(q: np.ndarray):
    """A 3-joint arm's gripper pose in R: yaw, then a pitch joint 0.4 m out, then a roll 0.3 m on."""
    from pydrake.math import RigidTransform, RotationMatrix

    return (RigidTransform(RotationMatrix.MakeZRotation(q[0]), [0.0, 0.0, 0.3]) @ RigidTransform([0.4, 0.0, 0.0])
            @ RigidTransform(RotationMatrix.MakeYRotation(q[1])) @ RigidTransform([0.3, 0.0, 0.0])
            @ RigidTransform(RotationMatrix.MakeXRotation(q[2])))


def _hand_eye_views(rng, X_RC, X_GB, offset: float, count: int, board, intrinsics):
    """``count`` views of a board mounted at X_GB on the three-joint arm before a camera at X_RC: the encoders'
    readings (the pitch joint reading ``offset`` more than it stands) and the corners with 0.1 px noise."""
    import cv2

    readings, corners = [], []
    for _ in range(500):
        if len(corners) == count:
            break
        q = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.6, 0.2), rng.uniform(-0.6, 0.6)])
        X_CB = X_RC.inverse() @ _arm_poses(q) @ X_GB
        if X_CB.rotation().col(2)[2] > -0.3:  # the board's face turned from the camera
            continue
        uv, _ = cv2.projectPoints(board.corners_B(), cv2.Rodrigues(X_CB.rotation().matrix())[0], X_CB.translation(),
                                  intrinsics.K, np.zeros(5))
        uv = uv.reshape(-1, 2) + rng.normal(0.0, 0.1, (len(board.corners_B()), 2))
        if np.all((uv > 0) & (uv < [640, 480])):
            readings.append(q + [0.0, offset, 0.0])
            corners.append(uv)
    assert len(corners) == count
    return readings, corners


def test_hand_eye_recovers_the_camera_the_board_and_an_encoder_offset():
    """Views synthesised from a known camera, board mount and pitch-encoder offset, corners with 0.1 px noise:
    the fit finds all three; from the encoders as read (no offset fitted) the camera is worse."""
    from pydrake.math import RigidTransform, RollPitchYaw

    from drake_grasp.perception.calibration import Intrinsics, solve_hand_eye

    rng = np.random.default_rng(3)
    board, intrinsics = Checkerboard(square=0.025), Intrinsics(580.0, 580.0, 320.0, 240.0)
    X_RC = RigidTransform(RollPitchYaw(-2.2, 0.0, np.pi / 2), [1.2, 0.0, 0.9])  # looking back at the arm
    X_GB = RigidTransform(RollPitchYaw(0.0, np.pi / 2, 0.0), [0.12, 0.0, 0.0])
    offset = np.radians(0.3)  # the pitch joint reads 0.3 deg more than it stands
    readings, corners = _hand_eye_views(rng, X_RC, X_GB, offset, 20, board, intrinsics)

    def kinematics(correction):
        return [_arm_poses(q - [0.0, correction[0], 0.0]) for q in readings]

    fit = solve_hand_eye(kinematics, corners, board, intrinsics, offset_sigma=np.radians([0.2]))
    error = fit.X_RC.inverse() @ X_RC
    assert np.linalg.norm(error.translation()) < 0.5e-3 and fit.reprojection_rms_px < 0.2
    assert abs(np.degrees(fit.offsets[0] - offset)) < 0.05
    assert len(fit.X_GB) == 1 and np.linalg.norm((fit.X_GB[0].inverse() @ X_GB).translation()) < 0.5e-3
    assert fit.views == 20 and fit.views_dropped == 0
    as_read = solve_hand_eye(lambda _: kinematics([0.0]), corners, board, intrinsics, offset_sigma=np.zeros(0))
    assert np.linalg.norm((as_read.X_RC.inverse() @ X_RC).translation()) > 3 * np.linalg.norm(error.translation())
    # A view whose board was found the wrong way round is dropped, and the fit is as good without it.
    corners[5] = corners[5][::-1].copy()
    kept = solve_hand_eye(kinematics, corners, board, intrinsics, offset_sigma=np.radians([0.2]))
    assert kept.views_dropped == 1 and kept.views == 19
    assert np.linalg.norm((kept.X_RC.inverse() @ X_RC).translation()) < 0.5e-3


def test_hand_eye_fits_a_board_mount_for_each_grip():
    """Two grips of the board (a robot showing it with each arm in turn), each with its own mount: one fit finds
    both mounts and the camera; a grip numbered without a view, or a view without a grip, is refused."""
    from pydrake.math import RigidTransform, RollPitchYaw

    from drake_grasp.perception.calibration import Intrinsics, solve_hand_eye

    rng = np.random.default_rng(4)
    board, intrinsics = Checkerboard(square=0.025), Intrinsics(580.0, 580.0, 320.0, 240.0)
    X_RC = RigidTransform(RollPitchYaw(-2.2, 0.0, np.pi / 2), [1.2, 0.0, 0.9])
    mounts = [RigidTransform(RollPitchYaw(0.0, np.pi / 2, 0.0), [0.12, 0.0, 0.0]),
              RigidTransform(RollPitchYaw(0.3, np.pi / 2, 0.0), [0.10, 0.01, 0.0])]
    offset = np.radians(0.25)
    readings, corners, grips = [], [], []
    for grip, X_GB in enumerate(mounts):
        r, c = _hand_eye_views(rng, X_RC, X_GB, offset, 12, board, intrinsics)
        readings, corners, grips = readings + r, corners + c, grips + [grip] * len(c)

    def kinematics(correction):
        return [_arm_poses(q - [0.0, correction[0], 0.0]) for q in readings]

    fit = solve_hand_eye(kinematics, corners, board, intrinsics, offset_sigma=np.radians([0.2]), grips=grips)
    assert np.linalg.norm((fit.X_RC.inverse() @ X_RC).translation()) < 0.5e-3
    assert [np.linalg.norm((X.inverse() @ X_GB).translation()) < 0.5e-3 for X, X_GB in zip(fit.X_GB, mounts)] == \
        [True, True]
    assert abs(np.degrees(fit.offsets[0] - offset)) < 0.05
    with pytest.raises(ValueError, match="grips must number"):
        solve_hand_eye(kinematics, corners, board, intrinsics, offset_sigma=np.radians([0.2]),
                       grips=[0 if g == 0 else 2 for g in grips])
    with pytest.raises(ValueError, match="a grip each"):
        solve_hand_eye(kinematics, corners, board, intrinsics, offset_sigma=np.radians([0.2]), grips=grips[:-1])


def test_calibrate_a_rendered_camera_and_measure_its_table(tmp_path):
    """The LWA 4D's workspace camera: intrinsics from held boards, the extrinsics from the arm showing a board
    (hand-eye), the table measured by the board laid on it through that camera."""
    out = tmp_path / "calibration"
    assert main(["calibrate", "lwa4d_table", "--camera", "workspace", "--views", "15", "--seed", "4",
                 "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["extrinsics"] == "hand-eye" and report["hand_eye"]["mount_frame"] == "world"
    assert report["focal_error_pct"] < 0.5 and report["principal_point_error_px"] < 2.0
    assert report["reprojection_rms_px"] < 0.5 and report["hand_eye"]["reprojection_rms_px"] < 1.0
    # The arm's first joint's offset is a turn of the whole arm, the camera's too: not observable from views.
    assert report["extrinsics_error"]["translation_mm"] < 10 and report["extrinsics_error"]["rotation_deg"] < 0.5
    assert abs(report["support"]["height_error_mm"]) < 1.0
    camera = CameraModel.from_yaml(out / "camera.yaml")  # what perceive --camera reads
    assert camera.width == 640 and abs(camera.fx - report["truth"]["fx"]) < 0.005 * report["truth"]["fx"]
    assert camera.mount_frame is None
    from drake_grasp.perception.calibration import read_support

    X_WT = read_support(out / "table.json")
    assert abs(X_WT.translation()[2] - 0.72 - report["support"]["height_error_mm"] / 1000.0) < 1e-6
    assert (out / "views" / "hand_eye0.png").is_file() and (out / "views" / "support.png").is_file()


def test_the_pr2_calibrates_its_head_camera_and_its_arms(tmp_path):
    """The board in each of the PR2's grippers in turn, its head turning between views: the camera in the head's
    frame within the issue's 3 mm and 0.3 deg, and the encoder offsets of both arms' joints that the views tell
    apart (not a chain's last joint, whose turn the board's or the camera's mount takes up) within 0.05 deg of
    the robot's own, written for its driver to take off."""
    from drake_grasp.perception.calibration import encoder_calibration_of
    from drake_grasp.scenarios.scenario import load_scenario
    from drake_grasp.scenarios.station import build_station

    out = tmp_path / "head"
    assert main(["calibrate", "pr2_tripod", "--camera", "head", "--views", "15", "--seed", "5",
                 "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["hand_eye"]["mount_frame"] == "pr2::head_tilt_link"
    assert report["hand_eye"]["arms"] == ["right", "left"]
    measured = encoder_calibration_of(out / "camera.yaml")
    assert set(measured) == set(report["hand_eye"]["offsets_fitted"]) and "head_tilt_joint" in measured
    scenario = load_scenario("pr2_tripod")
    scenario.sensing = "realistic"
    station = build_station(scenario)
    observable = [name for name in measured if not name.endswith(("wrist_roll_joint", "head_tilt_joint"))]
    assert len(observable) == 13
    for name in observable:
        own = station.encoder_offsets[station.plant.GetJointByName(name).position_start()]
        assert abs(np.degrees(measured[name] - own)) < 0.05, name
    # The driver that takes the calibration off reads those joints within the same 0.05 deg.
    scenario.robots["pr2"].encoder_calibration = measured
    calibrated = build_station(scenario)
    for name in observable:
        assert abs(np.degrees(calibrated.encoder_offsets[station.plant.GetJointByName(name).position_start()])) < 0.05
    assert report["focal_error_pct"] < 0.5 and report["principal_point_error_px"] < 2.0
    assert report["extrinsics_error"]["translation_mm"] < 3.0 and report["extrinsics_error"]["rotation_deg"] < 0.3
    camera = CameraModel.from_yaml(out / "camera.yaml")
    assert camera.mount_frame == "pr2::head_tilt_link" and camera.X_MC is not None
    assert "support" not in report  # a camera on a head measures no table


def test_calibrate_from_a_board_at_measured_poses(tmp_path):
    out = tmp_path / "board"
    assert main(["calibrate", "lwa4d_table", "--camera", "workspace", "--views", "10", "--extrinsics", "board",
                 "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["extrinsics"] == "board" and report["extrinsics_views"] >= 1
    assert report["extrinsics_error"]["translation_mm"] < 10
    table = json.loads((out / "table.json").read_text())  # the support as the board at the ruled marks shows it
    assert report["support"]["frame"] == "table::top" and abs(report["support"]["height_error_mm"]) < 2
    assert abs(table["height_m"] - 0.72) < 0.002


@pytest.mark.parametrize("argv, expected", [
    (["calibrate", "lwa4d_table", "--camera", "nope"], "no camera 'nope'"),
    (["calibrate", "lwa4d_table", "--camera", "workspace", "--views", "2"], "--views must be at least 3"),
    (["calibrate", "lwa4d_table", "--camera", "workspace", "--board-frame", "table::nowhere"], "no frame"),
    (["calibrate", "lwa4d_table", "--camera", "workspace", "--arm", "left"], "no arm 'left'"),
])
def test_calibrate_errors_are_one_line(tmp_path, capsys, argv, expected):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0]


def test_a_bad_encoder_calibration_file_is_one_error_naming_it(tmp_path):
    from drake_grasp.errors import UserError
    from drake_grasp.perception.calibration import encoder_calibration_of

    with pytest.raises(UserError, match="encoders.yaml: cannot read the robot's encoder calibration"):
        encoder_calibration_of(tmp_path / "camera.yaml")
    (tmp_path / "encoders.yaml").write_text("encoder_calibration: {elbow: high}\n")
    with pytest.raises(UserError, match="encoders.yaml: not an encoder calibration: field 'encoder_calibration'"):
        encoder_calibration_of(tmp_path / "camera.yaml")
