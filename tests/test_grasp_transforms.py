"""Trained-grasp arithmetic (paper eqs. 2-5): property-based round trips against Drake."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from drake_grasp.grasping.transforms import (
    from_homogeneous,
    grasp_pose,
    homogeneous,
    pregrasp_pose,
    rpy_from_matrix,
    taught_relative_grasp,
    top_down,
)

EXAMPLES = settings(max_examples=200, deadline=None)

unit = st.floats(-1.0, 1.0, allow_nan=False)
rotations = st.tuples(unit, unit, unit, unit).filter(lambda q: np.linalg.norm(q) > 0.1).map(
    lambda q: RotationMatrix(Quaternion(np.array(q) / np.linalg.norm(q))))
translations = st.tuples(*[st.floats(-2.0, 2.0, allow_nan=False)] * 3).map(np.array)
poses = st.builds(RigidTransform, rotations, translations)


def assert_close(X_A: RigidTransform, X_B: RigidTransform, tol: float = 1e-9) -> None:
    assert np.max(np.abs(homogeneous(X_A) - homogeneous(X_B))) < tol


@EXAMPLES
@given(poses, poses)
def test_grasp_pose_undoes_taught_relative_grasp(X_BO, X_BG):
    assert_close(grasp_pose(X_BO, taught_relative_grasp(X_BO, X_BG)), X_BG)


@EXAMPLES
@given(poses, poses, poses)
def test_moving_the_object_moves_the_grasp_rigidly(X_BO, X_BO_moved, X_BG):
    X_OG = taught_relative_grasp(X_BO, X_BG)
    X_BG_moved = grasp_pose(X_BO_moved, X_OG)
    assert_close(X_BG_moved, X_BO_moved @ X_BO.inverse() @ X_BG)
    assert_close(taught_relative_grasp(X_BO_moved, X_BG_moved), X_OG)


@EXAMPLES
@given(poses)
def test_homogeneous_round_trip(X):
    T = homogeneous(X)
    assert T.shape == (4, 4) and np.array_equal(T[3], [0, 0, 0, 1])
    assert np.array_equal(T[:3, :3], X.rotation().matrix()) and np.array_equal(T[:3, 3], X.translation())
    assert np.array_equal(homogeneous(from_homogeneous(T)), T)


def wrapped(angle: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * angle))


@EXAMPLES
@given(st.floats(-np.pi, np.pi), st.floats(-np.radians(89), np.radians(89)), st.floats(-np.pi, np.pi))
def test_rpy_from_matrix_is_drakes_roll_pitch_yaw(roll, pitch, yaw):
    R = RotationMatrix(RollPitchYaw(roll, pitch, yaw))
    got = np.array(rpy_from_matrix(homogeneous(RigidTransform(R, [0.1, 0.2, 0.3]))))
    assert np.max(np.abs(wrapped(got - RollPitchYaw(R).vector()))) < 1e-9
    assert np.max(np.abs(wrapped(got - [roll, pitch, yaw]))) < 1e-9
    assert np.array_equal(rpy_from_matrix(R.matrix()), tuple(got))


@EXAMPLES
@given(poses, st.floats(0.0, 0.5))
def test_pregrasp_is_distance_behind_along_minus_x(X_WG, distance):
    X_WG_pre = pregrasp_pose(X_WG, distance)
    assert np.array_equal(X_WG_pre.rotation().matrix(), X_WG.rotation().matrix())
    x_G = X_WG.rotation().col(0)
    assert np.max(np.abs(X_WG_pre.translation() - (X_WG.translation() - distance * x_G))) < 1e-12
    assert np.linalg.norm(X_WG_pre.translation() - X_WG.translation()) == pytest.approx(distance, abs=1e-12)


def _with(T: np.ndarray, index: tuple, value: float) -> np.ndarray:
    T = T.copy()
    T[index] = value
    return T


EYE = np.eye(4)


@pytest.mark.parametrize("T, message", [
    (np.eye(3), "4x4"),
    (_with(EYE, (0, 0), -1.0), "reflection"),
    (_with(EYE, (0, 0), 2.0), "orthonormal"),
    (_with(EYE, (0, 1), 1e-3), "orthonormal"),
    (_with(EYE, (3, 0), 0.5), "bottom row"),
    (_with(EYE, (0, 3), np.nan), "finite"),
])
def test_from_homogeneous_rejects_what_is_not_a_pose(T, message):
    with pytest.raises(ValueError, match=message):
        from_homogeneous(T)


@pytest.mark.parametrize("closing, y_W", [("along", lambda a: [np.cos(a), np.sin(a), 0.0]),
                                          ("across", lambda a: [-np.sin(a), np.cos(a), 0.0])])
def test_top_down_approaches_straight_down_and_closes_as_named(closing, y_W):
    for yaw in np.radians([0.0, 30.0, 125.0, -80.0]):
        R = top_down(yaw, closing).matrix()
        np.testing.assert_allclose(R[:, 0], [0, 0, -1], atol=1e-12)
        np.testing.assert_allclose(R[:, 1], y_W(yaw), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
