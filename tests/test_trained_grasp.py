"""The trained-grasp pipeline end to end: teach from vision and kinematics, then grasp from vision."""

import numpy as np
import pytest

from drake_grasp.experiments.teach import teach
from drake_grasp.experiments.trained_grasp import (
    TrialSpec,
    place_object,
    present,
    run_trial,
    symmetric_variants,
    trial_rig,
)
from drake_grasp.grasping.demonstrations import demonstration
from drake_grasp.poses import pose_error


@pytest.fixture(scope="module")
def wrench_side_grasps():
    return {("wrench", "side", arm): teach("wrench", "side", arm) for arm in ("right", "left")}


def test_teaching_records_the_demonstrated_grasp(wrench_side_grasps):
    taught = wrench_side_grasps[("wrench", "side", "right")]
    translation, rotation = pose_error(taught.X_OG, demonstration("wrench", "side"))
    assert translation < 0.002 and np.degrees(rotation) < 2.0  # IK tolerance plus vision error
    assert taught.vision_method == "color-markers" and taught.arm == "right"


def test_symmetric_variants_are_the_same_grasp_of_a_symmetric_object():
    X_OG = demonstration("wrench", "top")
    variants = symmetric_variants(X_OG, "x_half_turn")
    assert len(variants) == 2 and pose_error(variants[0], X_OG) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert np.degrees(pose_error(variants[1], X_OG)[1]) > 90


def test_place_object_puts_the_held_object_where_asked():
    from pydrake.math import RigidTransform, RollPitchYaw

    rig = trial_rig("tripod", "wrench")
    context = rig.station.diagram.CreateDefaultContext()
    X_WO = RigidTransform(RollPitchYaw(0.3, -0.2, 1.2), [0.6, -0.2, 0.95])
    place_object(rig.station, context, X_WO)
    actual = rig.station.holds[0].object.CalcPoseInWorld(rig.station.plant_context(context))
    translation, rotation = pose_error(actual, X_WO)
    assert translation < 1e-9 and rotation < 1e-9


def test_a_tripod_trial_grasps_the_wrench_from_vision(wrench_side_grasps):
    result = run_trial(TrialSpec(1, "wrench", "side", "tripod", "left"), 0, wrench_side_grasps)
    record = result.record()
    assert record["outcome"] == "success", record
    assert record["translation_error_mm"] < 10 and record["rotation_error_deg"] < 10
    assert record["grasp_done_after_pose_s"] < 5.0
    assert set(record) >= {"trial", "seed", "object", "grasp", "scenario", "arm", "outcome", "wall_time_s"}


@pytest.mark.parametrize("roll", [0.0, np.pi])
def test_planning_scene_puts_the_holder_where_the_camera_sees_it(roll):
    """A wrench turned half over looks the same to the markers; the depth image tells where its clamp is."""
    from pydrake.math import RigidTransform, RollPitchYaw
    from pydrake.systems.analysis import Simulator

    from drake_grasp.experiments.trained_grasp import look_at, planning_scene
    from drake_grasp.grasping.targets import PlanRequest

    rig = trial_rig("tripod", "wrench")
    station = rig.station
    context = station.diagram.CreateDefaultContext()
    station.diagram.GetInputPort("pr2.position_command").FixValue(context, look_at(station, context, "right"))
    X_WO = RigidTransform(RollPitchYaw(roll + 0.4, 0.1, 1.4), [0.58, -0.2, 0.95])
    place_object(station, context, X_WO)
    Simulator(station.diagram, context).AdvanceTo(0.15)  # the camera delivers its frames
    images = station.render("head", context)
    estimate = rig.method.estimator.estimate(images["rgb"], images["depth"], station.camera_model("head", context))
    assert estimate.valid, estimate.reason
    scene = station.diagram.CreateDefaultContext()
    robot = station.robots["pr2"].model
    depth = np.where(images["depth"] > 0, images["depth"], np.nan).astype(np.float32)
    request = PlanRequest([estimate], station.plant.GetPositions(station.plant_context(context), robot),
                          station.robots["pr2"].home, depth, station.camera_model("head", context), 0.15)
    planning_scene(station, scene, request, [rig.method.symmetry])
    head = station.plant.GetBodyByName("head", station.holds[0].holder.model_instance())
    p_true = head.EvalPoseInWorld(station.plant_context(context)).translation()
    p_model = head.EvalPoseInWorld(station.plant_context(scene)).translation()
    assert np.linalg.norm(p_model - p_true) < 0.005


@pytest.mark.parametrize("holder", ["tripod", "hand"])
def test_presentations_follow_the_experimenters_rules(holder, wrench_side_grasps):
    """The taught grasp approaches from the robot's side and the holder's free side; tripod heads tilt at
    most 60 deg; a person's forearm points away from the robot."""
    from drake_grasp.experiments.trained_grasp import TrialRun, look_at

    rig = trial_rig(holder, "wrench")
    hold = rig.station.holds[0]
    X_OG = wrench_side_grasps[("wrench", "side", "right")].X_OG
    rng = np.random.default_rng(5)
    for _ in range(20):
        trial = TrialRun(rig.trial)
        look_at(rig.station, trial.context, "right")
        X_WO = present(rig, trial, 0, rng, "wrench", "right", X_OG)
        R_WH = (X_WO @ hold.X_HO.inverse()).rotation().matrix()
        if holder == "tripod":
            assert R_WH[2, 2] >= 0.5
        else:
            assert -R_WH[0, 0] >= 0.3
        p_WB = X_WO @ (hold.X_HO.inverse() @ hold.holder.GetFixedPoseInBodyFrame().inverse()).translation()
        assert any(X.rotation().matrix()[0, 0] >= 0.3 and X.rotation().matrix()[2, 0] <= 0.3
                   and (p_WB - X.translation()) @ X.rotation().matrix()[:, 0] >= -0.01
                   for X in (X_WO @ V for V in symmetric_variants(X_OG, "x_half_turn")))
