"""Grasp rectangles: 5-D <-> Cornell corners, and which side is the opening."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from drake_grasp.grasping.rectangles import GraspRectangle, fold_angle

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
