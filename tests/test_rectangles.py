"""Grasp rectangles: 5-D <-> Cornell corners, which side is the opening, label transforms, the metric, angle bins."""

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from drake_grasp.perception.rectangles import (
    ANGLE_BINS,
    GraspRectangle,
    angle_difference,
    angle_to_bin,
    bin_to_angle,
    fold_angle,
    iou,
    matches,
    matches_any,
    rectangle_metric,
    rotation_matrix,
)

finite = st.floats(-1e3, 1e3)


@given(finite, finite, st.floats(-10, 10), st.floats(0.5, 200), st.floats(0.5, 200))
def test_corners_round_trip(x, y, theta, opening, jaw):
    rectangle = GraspRectangle(x, y, theta, opening, jaw)
    back = GraspRectangle.from_corners(rectangle.corners())
    assert np.allclose([back.x, back.y, back.opening, back.jaw], [x, y, opening, jaw], atol=1e-6)
    assert abs(np.sin(back.theta - rectangle.theta)) < 1e-6  # the same axis
    assert -np.pi / 2 < back.theta <= np.pi / 2


def test_the_first_edge_is_the_opening_and_angles_turn_counter_clockwise_on_screen():
    rectangle = GraspRectangle(100.0, 50.0, np.pi / 6, 40.0, 10.0)
    p = rectangle.corners()
    assert np.linalg.norm(p[1] - p[0]) == pytest.approx(40.0) and np.linalg.norm(p[2] - p[1]) == pytest.approx(10.0)
    assert p[1][1] < p[0][1]  # +30 deg: the opening rises to the right on the screen (rows grow downwards)


def test_a_half_turn_is_the_same_grasp_and_bad_values_are_refused():
    assert fold_angle(np.pi) == pytest.approx(0.0) and fold_angle(-np.pi / 2) == pytest.approx(np.pi / 2)
    with pytest.raises(ValueError, match="non-finite"):
        GraspRectangle(np.nan, 0, 0, 1, 1)
    with pytest.raises(ValueError, match="negative"):
        GraspRectangle(0, 0, 0, -1, 1)
    with pytest.raises(ValueError, match="4 finite"):
        GraspRectangle.from_corners(np.zeros((3, 2)))


def _same_points(a, b, atol=1e-6):
    """Two 4x2 corner sets hold the same points, in any order."""
    return all(np.min(np.linalg.norm(b - p, axis=1)) < atol for p in a)


def _mask(rectangle, shape=(200, 200)):
    image = np.zeros(shape, np.uint8)
    cv2.fillPoly(image, [np.round(rectangle.corners() * 16).astype(np.int32)], 255, shift=4)
    return image


def _centre_and_axis(mask):
    """Centroid (x, y) and the long axis' angle, counter-clockwise on screen, of a drawn rectangle."""
    m = cv2.moments(mask, binaryImage=True)
    axis = 0.5 * np.arctan2(2 * m["mu11"], m["mu20"] - m["mu02"])  # rows down: clockwise on screen
    return np.array([m["m10"] / m["m00"], m["m01"] / m["m00"]]), -axis


@given(st.floats(-300, 300), st.floats(-300, 300), st.floats(-4, 4), st.floats(-60, 60), st.floats(-60, 60),
       st.floats(0.2, 5))
def test_transforms_move_the_corners_as_the_image_map_does(dx, dy, angle, cx, cy, factor):
    cx, cy = float(np.float32(cx)), float(np.float32(cy))  # OpenCV takes the centre in float32
    rectangle = GraspRectangle(20.0, -10.0, 0.4, 30.0, 8.0)
    p = rectangle.corners()
    assert _same_points(rectangle.translated(dx, dy).corners(), p + [dx, dy])
    cv_turn = cv2.getRotationMatrix2D((cx, cy), np.degrees(angle), 1.0)
    assert np.allclose(rotation_matrix(angle, (cx, cy)), cv_turn)
    assert _same_points(rectangle.rotated(angle, (cx, cy)).corners(), p @ cv_turn[:, :2].T + cv_turn[:, 2])
    assert angle_difference(rectangle.rotated(angle, (cx, cy)).theta, rectangle.theta + angle) < 1e-9
    scaled = rectangle.scaled(factor, (cx, cy))
    assert _same_points(scaled.corners(), (p - [cx, cy]) * factor + [cx, cy], atol=1e-5)
    assert (scaled.opening, scaled.jaw) == pytest.approx((30.0 * factor, 8.0 * factor))


def test_labels_follow_the_warped_image():
    rectangle = GraspRectangle(90.0, 70.0, np.radians(20), 60.0, 14.0)
    turn = cv2.getRotationMatrix2D((100.0, 100.0), 50.0, 1.0)  # +50 deg: counter-clockwise on screen
    warped = cv2.warpAffine(_mask(rectangle), turn, (200, 200))
    centre, axis = _centre_and_axis(warped)
    moved = rectangle.rotated(np.radians(50), (100.0, 100.0))
    assert np.allclose(centre, [moved.x, moved.y], atol=0.3)
    assert angle_difference(axis, moved.theta) < np.radians(1) and moved.theta == pytest.approx(np.radians(70))
    resized = cv2.resize(_mask(rectangle), (140, 140), interpolation=cv2.INTER_AREA)
    centre, _ = _centre_and_axis(resized)
    small = rectangle.scaled(0.7, (-0.5, -0.5))
    assert np.allclose(centre, [small.x, small.y], atol=0.3)


def test_only_similarities_keep_a_rectangle():
    with pytest.raises(ValueError, match="similarity"):
        GraspRectangle(0, 0, 0, 10, 5).transformed(np.array([[2.0, 0, 0], [0, 1.0, 0]]))
    with pytest.raises(ValueError, match="positive"):
        GraspRectangle(0, 0, 0, 10, 5).scaled(0.0)


def test_iou_of_known_overlaps():
    square = GraspRectangle(0.0, 0.0, 0.0, 10.0, 10.0)
    assert iou(square, square) == pytest.approx(1.0)
    assert iou(square, square.translated(30.0, 0.0)) == 0.0
    assert iou(square, square.translated(5.0, 0.0)) == pytest.approx(50 / 150)  # half of each overlaps
    assert iou(square, square.rotated(np.pi / 4, (0.0, 0.0))) == pytest.approx(1 / np.sqrt(2))  # the octagon
    assert iou(GraspRectangle(0, 0, 0, 0, 0), GraspRectangle(0, 0, 0, 0, 0)) == 0.0


def test_angle_difference_folds_by_pi():
    assert angle_difference(np.radians(179), np.radians(-179)) == pytest.approx(np.radians(2))
    assert angle_difference(np.radians(80), np.radians(-80)) == pytest.approx(np.radians(20))
    assert angle_difference(0.0, np.pi / 2) == pytest.approx(np.pi / 2)


def test_the_metric_gates_angle_below_30_deg_and_iou_above_a_quarter():
    truth = GraspRectangle(100.0, 100.0, 0.0, 40.0, 40.0)
    turned_29, turned_31 = truth.rotated(np.radians(29), (100, 100)), truth.rotated(np.radians(31), (100, 100))
    assert iou(turned_31, truth) > 0.5  # the angle alone fails it
    assert matches(turned_29, truth) and not matches(turned_31, truth)
    assert matches(truth.rotated(np.radians(29 + 180), (100, 100)), truth)
    square = GraspRectangle(0.0, 0.0, 0.0, 10.0, 10.0)
    shifted = {r: square.translated(10 * (1 - r) / (1 + r), 0.0) for r in (0.24, 0.26)}  # IoU (10-d)/(10+d)
    assert iou(shifted[0.24], square) == pytest.approx(0.24) and iou(shifted[0.26], square) == pytest.approx(0.26)
    assert not matches(shifted[0.24], square) and matches(shifted[0.26], square)
    assert matches_any(shifted[0.26], [truth, square]) and not matches_any(shifted[0.24], [truth, square])
    assert not matches_any(square, [])


def test_top1_rectangle_metric():
    a, b = GraspRectangle(50, 50, 0, 30, 10), GraspRectangle(150, 50, 1.0, 30, 10)
    assert rectangle_metric([a, a, b], [[a], [b], [a, b]]) == pytest.approx(2 / 3)
    with pytest.raises(ValueError, match="image 1 has no ground-truth"):
        rectangle_metric([a, a], [[a], []])
    with pytest.raises(ValueError, match="2 predictions for 1 images"):
        rectangle_metric([a, a], [[a]])


def test_twenty_angle_bins_of_9_deg():
    assert ANGLE_BINS == 20
    assert [angle_to_bin(np.radians(d)) for d in (-89.9, -81.1, -81, 0, 4.4, 8.9, 9, 89.9, 90)] == \
           [0, 0, 1, 10, 10, 10, 11, 19, 0]
    assert angle_to_bin(np.radians(95)) == angle_to_bin(np.radians(-85)) == 0  # folded by pi
    assert bin_to_angle(0) == pytest.approx(np.radians(-85.5)) and bin_to_angle(10) == pytest.approx(np.radians(4.5))
    assert all(angle_to_bin(bin_to_angle(k)) == k for k in range(ANGLE_BINS))
    with pytest.raises(ValueError, match="0..19"):
        bin_to_angle(20)
