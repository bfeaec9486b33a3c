"""The trial rig: one diagram per worker, for any robot and camera, built once and reused across trials.

The rig's diagram is the design card's::

    station (MultibodyPlant, SceneGraph, RgbdSensor, PD drivers)
      -> perception_<i> (a pose estimator per object: colour image, depth image, camera pose -> estimate)
      -> planner (state machine) -> request -> grasp_transform -> ik -> trajectory_optimization -> plan
      -> planner.mode -> trajectory_source -> robot position / velocity commands;  planner -> gripper commands

A pipeline supplies the estimators, its grasp transform (with the trial's task as a context parameter), the
grasp motion's options, and how to present the objects and score the outcome; :class:`~drake_grasp.trials.runner.TrialRun`
simulates one trial on the rig and hands the final state to the pipeline's scorer.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, LeafSystem, OutputPort
from pydrake.systems.primitives import ConstantValueSource

from drake_grasp.errors import UserError
from drake_grasp.grasping.targets import GraspTransform
from drake_grasp.grasping.transform_system import GraspTransformSystem
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.camera_pose import CameraPoseRefinement, MountedCamera, ReferencePlane
from drake_grasp.perception.detections import Detection
from drake_grasp.perception.estimator_system import PoseEstimatorSystem
from drake_grasp.perception.methods import PoseEstimator
from drake_grasp.planning.grasp_motion import GraspMotionOptions, gripper_opening
from drake_grasp.planning.ik import IkOptions
from drake_grasp.planning.motion_systems import IkSystem, TrajectoryOptimizationSystem, TrajectorySource
from drake_grasp.planning.planner import GraspPlanner
from drake_grasp.planning.scene import PlanningScene
from drake_grasp.scenarios.station import Station
from drake_grasp.trials.contacts import ContactMonitor


class Annotate(Protocol):
    """Draws a detection on a copy of a frame, its caption on caption row ``row`` (one row per object)."""

    def __call__(self, rgb: np.ndarray, detection: Detection, camera: CameraModel, *, row: int = 0) -> np.ndarray: ...


@dataclass
class TrialRig:
    """A station with its perception, grasp transform, IK, trajectory optimisation, trajectory source and
    planner wired in one diagram, built once and reused across trials."""

    planning: PlanningScene
    diagram: Diagram
    robot: str
    camera: str
    estimators: list[PoseEstimatorSystem]
    planner: GraspPlanner
    grasp_transform: GraspTransformSystem
    ik: IkSystem
    trajectory_optimization: TrajectoryOptimizationSystem
    trajectory_source: TrajectorySource
    contact_monitor: ContactMonitor
    annotators: list[Annotate] = field(default_factory=list)
    calibration: CameraModel | None = None  # the calibrated camera perception and planning use, if any
    belief: OutputPort | None = None  # the port (of the trial diagram's systems) whose X_WC perception uses

    @property
    def station(self) -> Station:
        return self.planning.station

    def believed_camera(self, root: Context) -> CameraModel:
        """The camera perception and planning use (intrinsics and the pose the robot believes), in ``root``."""
        if self.calibration is not None:
            return self.calibration.with_pose(self.believed_camera_pose(root))
        station_context = self.diagram.GetSubsystemContext(self.station.diagram, root)
        return self.station.camera_model(self.camera, station_context).with_pose(self.believed_camera_pose(root))

    def believed_camera_pose(self, root: Context) -> RigidTransform:
        """The camera pose perception and planning use (the robot's belief, refined), in the trial's ``root``."""
        system = self.belief.get_system()
        return RigidTransform(self.belief.Eval(self.diagram.GetSubsystemContext(system, root)))


def build_trial_rig(planning: PlanningScene, *, robot: str, camera: str, estimators: Sequence[PoseEstimator],
                    transform: GraspTransform, targets: Sequence[str], motion: GraspMotionOptions | None = None,
                    annotators: Sequence[Annotate] = (), look_timeout: float = 1.0,
                    reference_plane: ReferencePlane | None = None, calibration: CameraModel | None = None,
                    streamer: LeafSystem | None = None) -> TrialRig:
    """The trial diagram around ``planning``'s station: one perception block per object seen by ``camera`` (or one
    for the whole scene), ``robot`` moved by the planning blocks (IK and trajectory optimisation plan in
    ``planning``, the rig's planning scene; the grasp ``transform`` was given it too), and a contact monitor for which the model
    instances ``targets`` are the objects that may be grasped. The camera the robot believes in is the
    simulator's intrinsics with the pose the robot measures (``<camera>.X_WC_measured``), under realistic
    sensing refined from a ``reference_plane`` (the floor, a table; :mod:`drake_grasp.perception.camera_pose`);
    or, given a ``calibration`` (a calibrated camera), its intrinsics and either its extrinsics throughout (a
    camera fixed in the world) or, for a camera on a head (its ``mount_frame``), its calibrated mount on the body
    the encoders put where they measure it (``<camera>.X_WB_measured``), refined from the plane as well. A
    ``streamer`` (e.g. :class:`~drake_grasp.control.serial_link.SerialStreamer`) gets the commanded posture on its
    ``q_commanded`` input, as the real arm's microcontroller would."""
    station = planning.station
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    context0 = station.diagram.CreateDefaultContext()
    layout = station.robots[robot]
    camera_model = calibration if calibration is not None else station.camera_model(camera, context0)
    plant = station.plant
    planner = builder.AddNamedSystem("planner", GraspPlanner(
        layout.home, {g: gripper_opening(station, robot, g) for g in layout.grippers},
        num_robot_positions=plant.num_positions(layout.model), camera=camera_model, timeout=look_timeout,
        objects=len(estimators), fingers={g: tuple(int(layout.position_slices[i]) for i in ends)
                                          for g, ends in layout.grippers.items()}, stopwatch=station.stopwatch))
    port = station.diagram.GetOutputPort
    believed = port(f"{camera}.X_WC_measured")  # the camera pose the robot believes
    mounted = calibration is not None and calibration.mount_frame is not None
    if mounted:
        body = station.camera_body(camera).scoped_name().to_string()
        if calibration.mount_frame != body:
            raise UserError(f"the calibrated camera hangs from '{calibration.mount_frame}', but the scenario's "
                            f"camera '{camera}' from '{body}': calibrate it on this scenario")
        mount = builder.AddNamedSystem("camera_mount", MountedCamera(calibration.X_MC))
        builder.Connect(port(f"{camera}.X_WB_measured"), mount.GetInputPort("X_WM"))
        believed = mount.GetOutputPort("X_WC")
    elif calibration is not None:
        believed = builder.AddNamedSystem("camera_calibration", ConstantValueSource(
            AbstractValue.Make(calibration.X_WC))).get_output_port()
    refinement = None
    if reference_plane is not None and (calibration is None or mounted) and station.scenario.sensing == "realistic":
        refinement = builder.AddNamedSystem("camera_pose", CameraPoseRefinement(camera_model, reference_plane))
        builder.Connect(port(f"{camera}.depth_image"), refinement.GetInputPort("depth_image"))
        builder.Connect(believed, refinement.GetInputPort("X_WC"))
        believed = refinement.GetOutputPort("X_WC")
    systems = []
    for i, estimator in enumerate(estimators):
        system = builder.AddNamedSystem(f"perception_{i}", PoseEstimatorSystem(estimator, camera_model,
                                                                                station.stopwatch))
        for output, name in ((port(f"{camera}.rgb_image"), "color_image"), (port(f"{camera}.depth_image"), "depth_image"),
                             (believed, "X_WC")):
            builder.Connect(output, system.GetInputPort(name))
        builder.Connect(system.GetOutputPort("estimate"),
                        planner.GetInputPort("estimate" if len(estimators) == 1 else f"estimate_{i}"))
        systems.append(system)
    builder.Connect(port(f"{robot}.position_measured"), planner.GetInputPort("position_measured"))
    builder.Connect(port(f"{robot}.state"), planner.GetInputPort("robot_state"))
    builder.Connect(port(f"{camera}.depth_image"), planner.GetInputPort("depth_image"))
    builder.Connect(believed, planner.GetInputPort("X_WC"))
    grasp_transform = builder.AddNamedSystem("grasp_transform", GraspTransformSystem(transform))
    # The IK block solves the pre-grasps with the motion's orientation constraint (a 5-DOF arm: "approach_closing").
    ik_options = IkOptions(orientation=motion.ik_orientation) if motion is not None else None
    ik = builder.AddNamedSystem("ik", IkSystem(planning, robot, ik_options))
    trajopt = builder.AddNamedSystem("trajectory_optimization", TrajectoryOptimizationSystem(planning, robot, motion))
    source = builder.AddNamedSystem("trajectory_source", TrajectorySource(layout.home))
    builder.Connect(planner.GetOutputPort("request"), grasp_transform.GetInputPort("request"))
    builder.Connect(grasp_transform.GetOutputPort("targets"), ik.GetInputPort("targets"))
    builder.Connect(planner.GetOutputPort("request"), ik.GetInputPort("request"))
    builder.Connect(ik.GetOutputPort("solutions"), trajopt.GetInputPort("solutions"))
    builder.Connect(planner.GetOutputPort("request"), trajopt.GetInputPort("request"))
    builder.Connect(trajopt.GetOutputPort("plan"), planner.GetInputPort("plan"))
    builder.Connect(planner.GetOutputPort("mode"), source.GetInputPort("mode"))
    for command in ("position_command", "velocity_command", "acceleration_command"):
        builder.Connect(source.GetOutputPort(command), station.diagram.GetInputPort(f"{robot}.{command}"))
    for gripper in layout.grippers:
        builder.Connect(planner.GetOutputPort(f"{gripper}_opening_command"),
                        station.diagram.GetInputPort(f"{robot}.{gripper}_opening_command"))
    if streamer is not None:
        builder.AddNamedSystem("serial_link", streamer)
        builder.Connect(source.GetOutputPort("position_command"), streamer.GetInputPort("q_commanded"))
    monitor = builder.AddNamedSystem("contact_monitor", ContactMonitor(station, robot, targets))
    builder.Connect(port("contact_results"), monitor.GetInputPort("contact_results"))
    builder.Connect(planner.GetOutputPort("mode"), monitor.GetInputPort("mode"))
    diagram = builder.Build()
    diagram.set_name("trial")
    return TrialRig(planning, diagram, robot, camera, systems, planner, grasp_transform, ik, trajopt, source, monitor,
                    list(annotators), calibration, believed)
