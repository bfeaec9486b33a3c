"""The trial diagram is the design card's, and its contact monitor catches any robot link touching anything."""

import numpy as np
import pytest
from pydrake.math import RigidTransform

from drake_grasp.pipelines.trained_grasp.trial import pose_holder, trial_rig

PR2_TIME_STEP = 0.002  # s: the shipped PR2 scenarios' plant step
from drake_grasp.trials.runner import TrialRun


def _connections(diagram):
    """(source system, output port) -> [(destination system, input port)] of a diagram."""
    edges = {}
    for (destination, input_index), (source, output_index) in diagram.connection_map().items():
        key = (source.get_name(), source.get_output_port(output_index).get_name())
        edges.setdefault(key, []).append((destination.get_name(), destination.get_input_port(input_index).get_name()))
    return edges


def test_the_trial_diagram_wires_perception_transform_ik_trajectories_and_planner():
    rig = trial_rig("tripod", "wrench", sensing="realistic").trial
    systems = {s.get_name() for s in rig.diagram.GetSystems()}
    assert systems == {"station", "camera_mount", "camera_pose", "perception_0", "planner", "grasp_transform", "ik",
                       "trajectory_optimization", "trajectory_source", "contact_monitor"}
    edges = _connections(rig.diagram)
    expected = [
        (("station", "head.rgb_image"), ("perception_0", "color_image")),
        (("station", "head.depth_image"), ("perception_0", "depth_image")),
        (("station", "head.X_WB_measured"), ("camera_mount", "X_WM")),  # the head as the encoders give it
        (("camera_mount", "X_WC"), ("camera_pose", "X_WC")),  # the calibrated camera on it
        (("station", "head.depth_image"), ("camera_pose", "depth_image")),
        (("camera_pose", "X_WC"), ("perception_0", "X_WC")),
        (("perception_0", "estimate"), ("planner", "estimate")),
        (("planner", "request"), ("grasp_transform", "request")),
        (("grasp_transform", "targets"), ("ik", "targets")),
        (("ik", "solutions"), ("trajectory_optimization", "solutions")),
        (("trajectory_optimization", "plan"), ("planner", "plan")),
        (("planner", "mode"), ("trajectory_source", "mode")),
        (("trajectory_source", "position_command"), ("station", "pr2.position_command")),
        (("trajectory_source", "velocity_command"), ("station", "pr2.velocity_command")),
        (("station", "contact_results"), ("contact_monitor", "contact_results")),
    ]
    for source, destination in expected:
        assert destination in edges.get(source, []), (source, destination)
    # Every input port of the blocks is connected (the station's camera shutter is the trial runner's).
    for system in rig.diagram.GetSystems():
        if system.get_name() == "station":
            continue
        for i in range(system.num_input_ports()):
            port = system.get_input_port(i)
            assert any(d == (system.get_name(), port.get_name()) for ds in edges.values() for d in ds), port.get_name()
    # Every output port of the blocks feeds something.
    for system in rig.diagram.GetSystems():
        if system.get_name() in ("station", "contact_monitor"):
            continue
        for i in range(system.num_output_ports()):
            assert (system.get_name(), system.get_output_port(i).get_name()) in edges, system.get_output_port(i)
    dot = rig.diagram.GetGraphvizString(max_depth=1)
    assert "grasp_transform" in dot and "trajectory_optimization" in dot


def _stage(holder: str, object_name: str, robot_link: str, p_L: list[float], holder_body: str, lift: float = 0.0):
    """A trial rig with the holder's ``holder_body`` put at point ``p_L`` of the PR2's ``robot_link`` (at home),
    simulated for 20 ms: the monitor's first contact."""
    rig = trial_rig(holder, object_name, sensing="ideal")
    station, plant = rig.station, rig.station.plant
    assert plant.time_step() == PR2_TIME_STEP
    trial = TrialRun(rig.trial)
    plant_context = station.plant_context(trial.context)
    p = plant.GetBodyByName(robot_link).EvalPoseInWorld(plant_context) @ np.array(p_L)
    hold = station.holds[0]
    model = hold.holder.model_instance()
    pose_holder(station, plant_context, hold.X_HO)
    X_WH = hold.holder.CalcPoseInWorld(plant_context)
    p_HB = X_WH.inverse() @ plant.GetBodyByName(holder_body, model).EvalPoseInWorld(plant_context).translation()
    pose_holder(station, plant_context, RigidTransform(p - p_HB + [0.0, 0.0, lift]) @ hold.X_HO)
    planner = rig.trial.planner
    planner.reset(rig.trial.diagram.GetMutableSubsystemContext(planner, trial.root), planner.q_home, [])
    station.initialize(trial.context)
    trial.simulator.Initialize()
    trial.simulator.AdvanceTo(0.02)
    monitor = rig.trial.contact_monitor
    return monitor.first_contact(rig.trial.diagram.GetSubsystemContext(monitor, trial.root))


@pytest.mark.parametrize("holder, object_name, robot_link, p_L, holder_body, lift, robot_part, holder_part", [
    ("tripod", "wrench", "r_forearm_roll_link", [0.2, 0.0, 0.0], "column", 0.05, "forearm", "tripod::column"),
    ("hand", "screwdriver", "r_gripper_palm_link", [0.11, 0.0, 0.0], "palm", 0.0, "gripper_palm", "hand::palm"),
])
def test_a_robot_link_touching_the_holder_is_caught_at_once(holder, object_name, robot_link, p_L, holder_body, lift,
                                                           robot_part, holder_part):
    contact = _stage(holder, object_name, robot_link, p_L, holder_body, lift)
    assert contact is not None and robot_part in contact.robot_body and holder_part in contact.other_body
    assert contact.time <= 2 * PR2_TIME_STEP  # at the first steps, not at a sampler's 50 ms
    assert "touched" in str(contact) and contact.mode == "home"


def test_nothing_is_touched_at_home():
    rig = trial_rig("tripod", "wrench", sensing="ideal")
    trial = TrialRun(rig.trial)
    planner = rig.trial.planner
    planner.reset(rig.trial.diagram.GetMutableSubsystemContext(planner, trial.root), planner.q_home, [])
    rig.station.initialize(trial.context)
    trial.simulator.Initialize()
    trial.simulator.AdvanceTo(0.05)
    monitor = rig.trial.contact_monitor
    assert monitor.first_contact(rig.trial.diagram.GetSubsystemContext(monitor, trial.root)) is None


def test_the_blocks_plan_in_turn_from_a_request():
    """The blocks' own methods called in turn, as their calcs run them in the diagram: a request -> grasp
    transform -> IK (its solutions, solved in its own block) -> trajectory optimisation, for the rig's own task."""
    from drake_grasp.grasping.targets import PlanRequest
    from drake_grasp.pipelines.trained_grasp.experiment import shipped_grasps
    from drake_grasp.pipelines.trained_grasp.trial import TaughtObject, TaughtTask, look_at, present
    from drake_grasp.planning.motion_systems import IkSolutions
    from drake_grasp.planning.planner import GraspPlan

    rig = trial_rig("tripod", "wrench", sensing="ideal")
    station = rig.station
    trial = TrialRun(rig.trial)
    look_at(station, trial.context, "right")
    grasps = {arm: shipped_grasps()[("wrench", "top", arm)] for arm in ("right", "left")}
    present(rig, trial, 0, np.random.default_rng(3), "wrench", "right", grasps["right"].X_OG)
    station.initialize(trial.context)
    images = station.render("head", trial.context)
    camera = station.camera_model("head", trial.context)
    estimate = rig.method.estimator.estimate(images["rgb"], images["depth"], camera)
    assert estimate.valid, estimate.reason
    model = station.robots["pr2"].model
    q_posture = station.diagram.GetOutputPort("pr2.position_measured").Eval(trial.context)
    request = PlanRequest([estimate], station.plant.GetPositions(station.plant_context(trial.context), model),
                          q_posture, np.where(images["depth"] > 0, images["depth"], np.nan), camera, 0.0)
    transform, ik, motion = rig.trial.grasp_transform.transform, rig.trial.ik, rig.trial.trajectory_optimization

    def plan_of(task):
        return motion.plan(ik.solutions(transform.targets(request, task), request), request)

    solutions = ik.solutions(transform.targets(request, TaughtTask.told(
        [TaughtObject(grasps, rig.method.symmetry, rig.instances[0])])), request)
    assert isinstance(solutions, IkSolutions) and solutions.candidates[0]  # the first candidate solved when read
    plan = motion.plan(solutions, request)
    assert isinstance(plan, GraspPlan) and plan.info["arm"] in ("right", "left") and plan.release_hold
    assert plan.to_pregrasp.end_time() > 0 and plan.approach.end_time() > 0 and plan.lift.end_time() > 0
    assert plan_of(None).outcome == "planning_failed"  # no task, no plan: said, not raised


def test_the_head_camera_the_trials_believe_is_the_pr2s_own_calibration():
    """The believed camera: the shipped calibration's intrinsics, its mount on the head placed by the head's
    encoders (then the floor's refinement); a calibration of another body's camera is refused."""
    from drake_grasp.errors import UserError
    from drake_grasp.perception.camera import CameraModel
    from drake_grasp.pipelines.trained_grasp.trial import HEAD_CAMERA
    from drake_grasp.trials.rig import build_trial_rig

    calibration = CameraModel.from_yaml(HEAD_CAMERA)
    rig = trial_rig("tripod", "wrench", sensing="realistic").trial
    trial = TrialRun(rig, (7, 0))
    rig.station.initialize(trial.context)
    trial.simulator.AdvanceTo(0.05)  # the encoders' first held reading
    believed = rig.believed_camera(trial.root)
    assert (believed.fx, believed.cx) == (calibration.fx, calibration.cx)
    station_context = rig.diagram.GetSubsystemContext(rig.station.diagram, trial.root)
    X_WH = rig.station.diagram.GetOutputPort("head.X_WB_measured").Eval(station_context)
    mount = rig.diagram.GetSubsystemByName("camera_mount")
    X_mounted = mount.GetOutputPort("X_WC").Eval(rig.diagram.GetSubsystemContext(mount, trial.root))
    np.testing.assert_allclose(X_mounted.GetAsMatrix4(), (X_WH @ calibration.X_MC).GetAsMatrix4(), atol=1e-12)
    truth = rig.station.camera_model("head", station_context).X_WC
    assert np.linalg.norm(believed.X_WC.translation() - truth.translation()) < 0.02
    other = CameraModel(640, 480, 577.0, 577.0, 319.0, 239.0, mount_frame="pr2::torso_lift_link",
                        X_MC=RigidTransform())
    with pytest.raises(UserError, match="hangs from 'pr2::torso_lift_link'"):
        build_trial_rig(rig.planning, robot="pr2", camera="head", estimators=[], transform=None, targets=[],
                        calibration=other)
