"""Pose-class's 44 classes: counts, folding by symmetry, and the class centres the gripper's yaw comes from."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from drake_grasp.perception.pose_classes import class_centre_yaw, pose_class, pose_classes, yaw_error_deg


def test_there_are_44_classes_as_the_paper_counts_them():
    classes = pose_classes()
    assert len(classes) == 44 and [c.index for c in classes] == list(range(44))
    counts = {name: sum(c.object == name for c in classes) for name in ("box", "screwdriver", "pen", "cup", "coke_bottle")}
    assert counts == {"box": 6, "screwdriver": 12, "pen": 6, "cup": 13, "coke_bottle": 7}
    assert pose_class("cup", 0.0, upright=True).yaw_centre_deg is None and class_centre_yaw(
        pose_class("cup", 0.0, upright=True).index) is None


def test_symmetric_objects_fold_their_yaw():
    assert pose_class("box", 10.0) == pose_class("box", 190.0) == pose_class("box", -170.0)
    assert pose_class("screwdriver", 10.0) != pose_class("screwdriver", 190.0)
    assert pose_class("pen", 29.9).index + 1 == pose_class("pen", 30.1).index
    with pytest.raises(ValueError, match="no upright"):
        pose_class("box", 0.0, upright=True)
    with pytest.raises(KeyError, match="wrench"):
        pose_class("wrench", 0.0)


@given(st.sampled_from(["box", "screwdriver", "pen", "cup", "coke_bottle"]), st.floats(-1e4, 1e4))
def test_a_class_centre_is_within_half_a_class_of_every_yaw_in_it(name, yaw):
    c = pose_class(name, yaw)
    assert yaw_error_deg(name, np.degrees(class_centre_yaw(c.index)), yaw) <= 15.0 + 1e-6
