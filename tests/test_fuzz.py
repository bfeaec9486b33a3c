"""Property and fuzz tests of the readers and the geometry: whatever a user's file or numbers hold (NaN, inf,
empty, huge, the wrong type), a reader gives a valid value or a one-line UserError, and the maths gives a
defined answer or a ValueError; never another exception."""

import json

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydrake.math import RigidTransform

from drake_grasp.campaigns.campaign import load_records
from drake_grasp.errors import UserError
from drake_grasp.grasping.taught import load_taught_grasp
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.rectangles import GraspRectangle, iou, rectangle_metric
from drake_grasp.scenarios.scenario import load_scenario

FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
anything = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12), st.floats(allow_nan=True, allow_infinity=True),
                     st.text(max_size=8), st.lists(st.floats(allow_nan=True), max_size=5))
numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**30, 10**30))
CAMERA_KEYS = ("width", "height", "fx", "fy", "cx", "cy", "skew", "X_WC")


def _assert_one_line(error: UserError) -> None:
    assert str(error) and "\n" not in str(error)


GOOD_CAMERA = {"width": 64, "height": 48, "fx": 60.0, "fy": 60.0, "cx": 31.5, "cy": 23.5}


NASTY = st.sampled_from([float("nan"), float("inf"), -float("inf"), 0, -1, 1.7, 1e300, 10**30, True, "abc", None,
                         [1, 2], {"a": 1}])


@settings(max_examples=150, deadline=None)
@given(st.dictionaries(st.sampled_from(CAMERA_KEYS + ("extra",)), st.one_of(NASTY, numbers, anything), max_size=3),
       st.sets(st.sampled_from(tuple(GOOD_CAMERA)), max_size=1))
def test_a_camera_from_any_mapping_is_valid_or_a_user_error(changes, dropped):
    data = {**{k: v for k, v in GOOD_CAMERA.items() if k not in dropped}, **changes}
    try:
        camera = CameraModel.from_dict(data, "camera.yaml")
    except UserError as e:
        _assert_one_line(e)
        return
    values = np.array([camera.fx, camera.fy, camera.cx, camera.cy, camera.skew])
    assert np.all(np.isfinite(values)) and camera.fx > 0 and camera.fy > 0
    assert camera.width > 0 and camera.height > 0


@FUZZ
@given(st.text(max_size=200))
def test_a_camera_file_of_any_text_is_valid_or_a_user_error(tmp_path, text):
    path = tmp_path / "camera.yaml"
    path.write_text(text)
    try:
        CameraModel.from_yaml(path)
    except UserError as e:
        _assert_one_line(e)


_GRASP = {"schema": "drake_grasp/taught_grasp", "version": 1}


@FUZZ
@given(st.one_of(st.text(max_size=200), st.dictionaries(st.text(max_size=10), anything, max_size=6)))
def test_a_taught_grasp_file_of_anything_is_a_user_error(tmp_path, content):
    path = tmp_path / "grasp.yaml"
    path.write_text(content if isinstance(content, str) else yaml.safe_dump(content))
    with pytest.raises(UserError) as error:
        load_taught_grasp(path)
    _assert_one_line(error.value)


@FUZZ
@given(st.text(max_size=300))
def test_a_scenario_of_any_text_is_valid_or_a_user_error(text):
    try:
        load_scenario("fuzz.yaml", text=text)
    except UserError as e:
        _assert_one_line(e)


@FUZZ
@given(st.lists(st.one_of(st.text(max_size=30), st.builds(lambda t: json.dumps({"trial": t}), st.integers(0, 5))),
                max_size=8))
def test_trial_records_of_any_lines_load_or_name_the_line(tmp_path, lines):
    path = tmp_path / "trials.jsonl"
    path.write_text("\n".join(lines) + "\n")
    try:
        records = load_records(path, [type("Spec", (), {"trial": i})() for i in range(6)])
    except UserError as e:
        _assert_one_line(e)
        assert "line" in str(e)
        return
    assert all(isinstance(r, dict) and r["trial"] == t for t, r in records.items())


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=5, max_size=5))
def test_a_grasp_rectangle_is_finite_or_refused(values):
    try:
        rectangle = GraspRectangle(*values)
    except ValueError:
        assert not np.all(np.isfinite(values)) or values[3] < 0 or values[4] < 0 or np.max(np.abs(values)) > 1e9
        return
    assert np.all(np.isfinite(rectangle.corners()))


huge = st.floats(-1e9, 1e9)
sizes = st.floats(0.0, 1e9)


rectangles = st.builds(GraspRectangle, huge, huge, st.floats(-10, 10), sizes, sizes)


@given(rectangles, rectangles)
def test_the_jaccard_index_stays_in_0_1_for_any_finite_rectangles(a, b):
    value = iou(a, b)
    assert 0.0 <= value <= 1.0 + 1e-9


def test_the_rectangle_metric_refuses_what_it_cannot_score():
    box = GraspRectangle(10, 10, 0.0, 20, 10)
    for predictions, truths in (([], []), ([box], [[]]), ([box, box], [[box]])):
        with pytest.raises(ValueError):
            rectangle_metric(predictions, truths)


@given(st.lists(st.tuples(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6),
                          st.floats(allow_nan=True, allow_infinity=True)), max_size=20))
def test_deprojection_keeps_finite_pixels_finite_and_marks_the_rest(pixels):
    camera = CameraModel(64, 48, 60.0, 60.0, 31.5, 23.5, X_WC=RigidTransform([0.1, 0.2, 1.0]))
    uv = np.array([p[:2] for p in pixels], float).reshape(-1, 2)
    z = np.array([p[2] for p in pixels], float)
    with np.errstate(invalid="ignore", over="ignore"):
        p_W = camera.deproject(uv, z)
    assert p_W.shape == (len(pixels), 3)
    finite = np.isfinite(z) & (np.abs(z) < 1e100)
    assert np.all(np.isfinite(p_W[finite]))
    assert not np.any(np.all(np.isfinite(p_W[~np.isfinite(z)]), axis=1))


@FUZZ
@given(st.integers(0, 2**32 - 1), st.sampled_from(["noise", "black", "white", "stripes"]))
def test_a_frame_without_a_board_finds_no_corners(seed, kind):
    from drake_grasp.perception.calibration import Checkerboard, find_corners

    rng = np.random.default_rng(seed)
    frame = {"noise": rng.integers(0, 256, (120, 160, 3)), "black": np.zeros((120, 160, 3)),
             "white": np.full((120, 160, 3), 255),
             "stripes": np.tile((np.arange(160) // 8 % 2 * 255)[None, :, None], (120, 1, 3))}[kind].astype(np.uint8)
    assert find_corners(frame, Checkerboard()) is None


@FUZZ
@given(st.integers(0, 5), st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([54, 10, 0]))
def test_calibration_from_too_few_or_broken_views_is_refused(views, value, count):
    """Fewer than 3 views, corners that are NaN, inf, all in one place or the wrong number: a ValueError, never
    OpenCV's assertion or a calibration made of nothing."""
    from drake_grasp.perception.calibration import Checkerboard, calibrate_intrinsics

    board = Checkerboard()
    with pytest.raises(ValueError):
        calibrate_intrinsics([np.full((count, 2), value)] * views, board, (640, 480))
