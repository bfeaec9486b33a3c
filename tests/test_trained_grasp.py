"""The trained-grasp pipeline end to end: teach from vision and kinematics, then grasp from vision."""

import numpy as np
import pytest
from helpers import planning_for

from drake_grasp.pipelines.trained_grasp.demonstrations import DEMONSTRATIONS
from drake_grasp.pipelines.trained_grasp.teach import teach
from drake_grasp.pipelines.trained_grasp.trial import (
    TrialSpec,
    place_object,
    present,
    run_trial,
    symmetric_variants,
    trial_rig,
)
from drake_grasp.planning.ik import plant_positions
from drake_grasp.poses import pose_error


@pytest.fixture(scope="module")
def wrench_side_grasps():
    return {("wrench", "side", arm): teach("wrench", "side", arm) for arm in ("right", "left")}


def test_teaching_records_the_demonstrated_grasp(wrench_side_grasps):
    """Taught as the trials sense: the demonstration with the errors of vision, the believed camera and the arm's
    encoders (a few mm); another teaching session on the same robot differs by its sensor noise alone."""
    taught = wrench_side_grasps[("wrench", "side", "right")]
    translation, rotation = pose_error(taught.X_OG, DEMONSTRATIONS[("wrench", "side")])
    assert 0.0005 < translation < 0.015 and np.degrees(rotation) < 5.0
    assert taught.vision_method == "color-markers" and taught.arm == "right"
    again = teach("wrench", "side", "right", seed=1)
    assert 0.0 < pose_error(again.X_OG, taught.X_OG)[0] < 0.002


def test_symmetric_variants_are_the_same_grasp_of_a_symmetric_object():
    X_OG = DEMONSTRATIONS[("wrench", "top")]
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
    """The planner knows no tripod: it plans against boxes from depth and touches nothing but the wrench (a
    link touching the tripod would be a ``collision``)."""
    result = run_trial(TrialSpec(1, "wrench", "side", "tripod", "left"), 0, wrench_side_grasps)
    record = result.record()
    assert record["outcome"] == "success", record
    assert record["planning_scene"] == "depth" and record["obstacles"] > 0 and record["planning_scene_s"] > 0
    assert record["translation_error_mm"] < 10 and record["rotation_error_deg"] < 10
    assert record["grasp_done_after_pose_s"] < 5.0
    assert set(record) >= {"trial", "seed", "object", "grasp", "scenario", "arm", "outcome", "wall_time_s"}


def _seen_tripod_scene(roll: float):
    """A wrench on a tripod in front of the right arm, seen once by the head camera, and the planning scene
    the planner builds from that frame: (station, true X_WO, the true context, the scene context, its poses
    and perceived world)."""
    from pydrake.math import RigidTransform, RollPitchYaw
    from pydrake.systems.analysis import Simulator

    from drake_grasp.grasping.targets import PlanRequest
    from drake_grasp.pipelines.trained_grasp.trial import (
        TaughtObject,
        leave_unknown_out_of_renders,
        look_at,
        planning_scene,
    )

    rig = trial_rig("tripod", "wrench")
    station = rig.station
    context = station.diagram.CreateDefaultContext()
    station.diagram.GetInputPort("pr2.position_command").FixValue(context, look_at(station, context, "right"))
    X_WO = RigidTransform(RollPitchYaw(roll + 0.4, 0.1, 1.4), [0.58, -0.2, 0.95])
    place_object(station, context, X_WO)
    Simulator(station.diagram, context).AdvanceTo(0.15)  # the camera delivers its frames
    images = station.render("head", context)
    camera = station.camera_model("head", context)
    estimate = rig.method.estimator.estimate(images["rgb"], images["depth"], camera)
    assert estimate.valid, estimate.reason
    depth = np.where(images["depth"] > 0, images["depth"], np.nan).astype(np.float32)
    request = PlanRequest([estimate], station.plant.GetPositions(station.plant_context(context),
                                                                 station.robots["pr2"].model),
                          station.robots["pr2"].home, depth, camera, 0.15, [(depth, camera)])
    scene = station.diagram.CreateDefaultContext()
    leave_unknown_out_of_renders(station, scene, tuple(rig.instances))
    poses, world = planning_scene(station, scene, request, [TaughtObject({}, rig.method.symmetry, rig.instances[0])])
    return station, X_WO, context, scene, poses, world


def _box_distance(box, p_W: np.ndarray) -> float:
    return float(np.linalg.norm(np.maximum(np.abs(p_W - box.p_WB) - box.size / 2, 0.0)))


@pytest.mark.parametrize("roll", [0.0, np.pi])
def test_the_planning_scene_sees_an_unknown_tripod_from_depth_alone(roll):
    """The planner is told nothing of the tripod: the roll comes from the wrench's own depth (right up to the
    wrench's half-turn symmetry, which leaves its shape and grasps the same); the tripod's column is there as boxes from the depth frame, the wrench is
    not, and the tripod's model is not among what the planners check."""
    station, X_WO, context, scene, poses, world = _seen_tripod_scene(roll)
    assert np.degrees(pose_error(poses[0], X_WO, "x_half_turn")[1]) < 10
    holder = station.holds[0].holder.model_instance()
    assert station.plant.GetModelInstanceName(holder) not in world.known
    p_WC = station.plant.GetBodyByName("column", holder).EvalPoseInWorld(station.plant_context(context)).translation()
    assert min(_box_distance(box, p_WC - [0.0, 0.0, 0.1]) for box in world.boxes) < 0.02
    assert min(_box_distance(box, X_WO.translation()) for box in world.boxes) > 0.01


def test_ik_keeps_clear_of_the_tripod_it_saw():
    """The same gripper pose across the tripod's column: IK finds it in a perceived world without boxes (the
    tripod's model is not checked) and refuses it in the world the depth frame built."""
    from pydrake.math import RigidTransform, RotationMatrix

    from drake_grasp.perception.obstacles import PerceivedWorld
    from drake_grasp.planning.ik import IkOptions, solve_arm_ik

    station, _, context, scene, _, world = _seen_tripod_scene(0.0)
    holder = station.holds[0].holder.model_instance()
    p_WC = station.plant.GetBodyByName("column", holder).EvalPoseInWorld(station.plant_context(context)).translation()
    # Approach forward with the fingers closing vertically: the column runs between them through both.
    X_WG = RigidTransform(RotationMatrix(np.column_stack([[1, 0, 0], [0, 0, 1], [0, -1, 0]])), p_WC - [0, 0, 0.1])
    try:
        planning_for(station).use_world(PerceivedWorld([], world.known))
        assert solve_arm_ik(planning_for(station), plant_positions(station, scene), ("pr2", "right"), X_WG, IkOptions()).success
        planning_for(station).use_world(world)
        assert not solve_arm_ik(planning_for(station), plant_positions(station, scene), ("pr2", "right"), X_WG, IkOptions()).success
    finally:
        planning_for(station).use_world(None)


@pytest.mark.parametrize("holder", ["tripod", "hand"])
def test_presentations_follow_the_experimenters_rules(holder, wrench_side_grasps):
    """The taught grasp approaches from the robot's side and the holder's free side; tripod heads tilt at
    most 60 deg; a person's forearm points away from the robot."""
    from drake_grasp.pipelines.trained_grasp.trial import TrialRun, look_at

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


def _run_taught(rig, grasps: dict, side: str, seed: int, lateral=None):
    """Present the wrench to ``side`` (as a trial does), run the trial from home with the search looks, and
    return (outcome, the presented pose X_WO)."""
    from drake_grasp.pipelines.trained_grasp.trial import LATERAL, TaughtObject, TaughtTask, TrialRun, search_looks

    trial = TrialRun(rig.trial, (seed, 0))
    X_WO = present(rig, trial, 0, np.random.default_rng([seed, 0]), "wrench", side, grasps[side].X_OG,
                   lateral or LATERAL)
    trial.set_task(TaughtTask.told([TaughtObject(grasps, rig.method.symmetry, rig.instances[0])]))
    return trial, trial.run(rig.station.robots["pr2"].home, search_looks(rig.station)), X_WO


def test_a_lift_through_the_clamp_is_a_failure(wrench_side_grasps):
    """Lifting down, into the tripod's clamp: the planner knows no clamp and finishes, but after release the
    wrench collides with its holder, so the clamp holds it back and twists it in the fingers (without holder
    collisions it would follow the gripper exactly)."""
    from drake_grasp.pipelines.trained_grasp.trial import score_hold
    from drake_grasp.planning.planner import Mode

    rig = trial_rig("tripod", "wrench", lift_height=-0.06)
    grasps = {arm: wrench_side_grasps[("wrench", "side", arm)] for arm in ("right", "left")}
    trial, outcome, X_WO = _run_taught(rig, grasps, "right", seed=0)
    assert outcome.status.mode == Mode.DONE, outcome.unfinished()
    arm = outcome.status.plan.info["arm"]
    result, reason, _, rotation_deg = score_hold(rig.station, trial.context, 0, arm, X_WO, grasps[arm].X_OG,
                                                 rig.method.symmetry, outcome)
    assert result != "success" and reason
    assert rotation_deg > 10.0


def test_the_search_finds_an_object_outside_the_first_view(wrench_side_grasps):
    """The head starts at home, looking ahead; a wrench held far to the right is found by the search looks,
    and the arm on the side it was seen on grasps it."""
    from drake_grasp.poses import pose_error

    rig = trial_rig("tripod", "wrench")
    grasps = {arm: wrench_side_grasps[("wrench", "side", arm)] for arm in ("right", "left")}
    _, outcome, X_WO = _run_taught(rig, grasps, "right", seed=2, lateral=(0.40, 0.45))
    looks = sum(1 for mode, _ in outcome.status.history if mode == "look")
    assert looks >= 1
    estimate = outcome.status.estimates[0]
    assert estimate.valid and pose_error(estimate.X_WO, X_WO, "x_half_turn")[0] < 0.01
    assert outcome.status.plan is not None and outcome.status.plan.info["arm"] == "right"


def test_the_gripper_withdraws_the_object_away_from_what_holds_it():
    from drake_grasp.perception.obstacles import ObstacleBox
    from drake_grasp.pipelines.trained_grasp.trial import WITHDRAW, withdrawal

    p_WO = np.array([0.6, -0.2, 1.0])

    def box(offset, size=(0.04, 0.04, 0.04)):
        return ObstacleBox(p_WO + np.array(offset), np.array(size))

    assert withdrawal(p_WO, []) is None  # nothing holds it: a straight lift
    assert withdrawal(p_WO, [box([0.0, 0.0, -0.08])]) is None  # a clamp below: the lift takes it out
    assert withdrawal(p_WO, [box([0.5, 0.0, 0.0])]) is None  # too far to be its holder
    side = withdrawal(p_WO, [box([0.08, 0.0, 0.0]), box([0.12, 0.0, 0.0], (0.1, 0.05, 0.05))])
    assert side == pytest.approx([-WITHDRAW, 0.0, 0.0])  # a hand in front: back towards the robot
    above = withdrawal(p_WO, [box([0.0, 0.06, 0.06])])
    assert above == pytest.approx([0.0, -WITHDRAW / np.sqrt(2), -WITHDRAW / np.sqrt(2)])  # from above: down and out


def test_a_users_object_is_registered_by_name_and_bad_registrations_are_refused(tmp_path):
    """register_object makes an object known to the rig by its name (the bring-your-own notebook runs trials on
    one); a shipped object's name, an unknown name and a holder with no hold point are one-line errors."""
    from functools import partial

    from pydrake.math import RigidTransform

    from drake_grasp.assets.objects import write_planar_object
    from drake_grasp.errors import UserError
    from drake_grasp.paths import sdf_root
    from drake_grasp.perception.methods import make_method
    from drake_grasp.pipelines.trained_grasp.trial import HeldObject, held_object, object_kind, register_object

    photo = sdf_root() / "textures" / "sticker_book_cover.png"
    sdf = write_planar_object(tmp_path, "test_user_book", photo, 0.2, 0.27)

    def book(name: str) -> HeldObject:
        return HeldObject(name, f"file://{sdf}", "homography", partial(make_method, "homography", name, photo,
                                                                       (0.2, 0.27)),
                          {"tripod": RigidTransform([-0.07, 0.0, -0.0025])}, "book", {"side": RigidTransform()})

    with pytest.raises(UserError, match="shipped object's name"):
        register_object(book("wrench"))
    with pytest.raises(UserError, match="unknown object 'anvil'"):
        held_object("anvil")
    register_object(book("test_user_book"))
    assert object_kind("test_user_book") == "book" and held_object("test_user_book").file.endswith(".sdf")
    assert held_object("wrench").X_OH.keys() == {"tripod", "hand"} and object_kind("wrench") == "tool"
    with pytest.raises(UserError, match="no hold point for a hand"):
        trial_rig("hand", "test_user_book")
    rig = trial_rig("tripod", "test_user_book")
    assert rig.instances == ["test_user_book"] and rig.method.name == "homography"


def test_an_open_finger_that_pushes_the_object_out_of_the_hand_is_dropped(wrench_side_grasps):
    """The taught grasp shifted 4.5 cm along the closing axis puts one open finger onto the wrench's bar: the
    approach pushes it, the person's hand gives way (over 20 N) and the wrench falls, which scores ``dropped``
    and says so."""
    from dataclasses import replace

    from pydrake.math import RigidTransform

    from drake_grasp.pipelines.trained_grasp.trial import score_hold
    from drake_grasp.planning.planner import Mode

    rig = trial_rig("hand", "wrench")
    shifted = {arm: replace(g, X_OG=g.X_OG @ RigidTransform([0.0, 0.045, 0.0]))
               for (_, _, arm), g in wrench_side_grasps.items()}
    trial, outcome, X_WO = _run_taught(rig, shifted, "right", seed=3)
    assert outcome.status.mode == Mode.DONE, outcome.unfinished()
    assert outcome.hand_overs[0].pushed is not None and outcome.hand_overs[0].pushed > 20.0
    arm = outcome.status.plan.info["arm"]
    result, reason, *_ = score_hold(rig.station, trial.context, 0, arm, X_WO, shifted[arm].X_OG, rig.method.symmetry,
                                    outcome)
    assert result == "dropped" and "pushed the object out" in reason
