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


def test_calibrate_a_rendered_camera(tmp_path):
    out = tmp_path / "calibration"
    assert main(["calibrate", "lwa4d_table", "--camera", "workspace", "--views", "15", "--seed", "4",
                 "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    for key in ("intrinsics", "truth", "focal_error_pct", "principal_point_error_px", "reprojection_rms_px",
                "extrinsics_error"):
        assert key in report
    assert report["focal_error_pct"] < 0.5 and report["principal_point_error_px"] < 2.0
    assert report["reprojection_rms_px"] < 0.5
    assert report["extrinsics_error"]["translation_mm"] < 10 and report["extrinsics_error"]["rotation_deg"] < 0.5
    camera = CameraModel.from_yaml(out / "camera.yaml")  # what perceive --camera reads
    assert camera.width == 640 and abs(camera.fx - report["truth"]["fx"]) < 0.005 * report["truth"]["fx"]
    assert (out / "views" / "extrinsics.png").is_file()


@pytest.mark.parametrize("argv, expected", [
    (["calibrate", "lwa4d_table", "--camera", "nope"], "no camera 'nope'"),
    (["calibrate", "lwa4d_table", "--camera", "workspace", "--views", "2"], "--views must be at least 3"),
    (["calibrate", "lwa4d_table", "--camera", "workspace", "--board-frame", "table::nowhere"], "no frame"),
])
def test_calibrate_errors_are_one_line(tmp_path, capsys, argv, expected):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0]
