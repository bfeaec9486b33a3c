"""Shared grasp execution: the trial rig (one diagram per worker, for any robot and camera) and the trial runner.

The rig's diagram is the design card's::

    station (MultibodyPlant, SceneGraph, RgbdSensor, PD drivers)
      -> perception_<i> (a pose estimator per object: colour image, depth image, camera pose -> estimate)
      -> planner (state machine) -> request -> grasp_transform -> ik -> trajectory_optimization -> plan
      -> planner.mode -> trajectory_source -> robot position / velocity commands;  planner -> gripper commands

A pipeline supplies the estimators, its grasp transform (with the trial's task as a context parameter), the
grasp motion's options, and how to present the objects and score the outcome; :class:`TrialRun` simulates one
trial on the rig and hands the final state to the pipeline's scorer.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, LeafSystem, State
from pydrake.systems.primitives import ConstantValueSource

from drake_grasp.experiments.campaign import Output
from drake_grasp.grasping.systems import GraspTransformSystem
from drake_grasp.grasping.targets import GraspTransform
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.camera_pose import CameraPoseRefinement, ReferencePlane
from drake_grasp.perception.detections import Detection
from drake_grasp.perception.methods import PoseEstimator
from drake_grasp.perception.systems import PoseEstimatorSystem
from drake_grasp.planning.grasp_motion import GraspMotionOptions, gripper_opening
from drake_grasp.planning.ik import IkOptions
from drake_grasp.planning.planner import CLOSED_MODES, GraspPlanner, Mode, PlannerStatus
from drake_grasp.planning.systems import IkSystem, TrajectoryOptimizationSystem, TrajectorySource
from drake_grasp.scenarios.station import Station
from drake_grasp.visualization.meshcat import draw_triad

MAX_SIM_TIME = 14.0  # s per trial
CONTACT_FORCE = 0.05  # N: a touch lighter than this (solver noise at a grazing contact) is not a contact
CHUNK = 0.05  # s between the trial runner's checks (release, contacts, end)
Annotate = Callable[[np.ndarray, Detection, CameraModel], np.ndarray]


@dataclass(frozen=True)
class Contact:
    """The first forbidden contact of a trial: which robot body touched what, when, in which planner mode."""

    robot_body: str
    other_body: str
    time: float
    mode: str

    def __str__(self) -> str:
        return f"{self.robot_body} touched {self.other_body} at {self.time:.3f} s ({self.mode})"


class ContactMonitor(LeafSystem):
    """Watches the plant's contact results at every simulation step and keeps the first forbidden contact: any
    robot link touching anything (a holder, a hand, the table, another object, the robot's other arm), except
    the grasp targets touched by the fingers.

    Inputs ``contact_results`` (the station's) and ``mode`` (the planner's status). State: the first
    :class:`Contact` (None while there is none); :meth:`first_contact` reads it. The grasp targets are a
    parameter, ``targets`` at construction, another trial's with :meth:`set_targets`.
    """

    def __init__(self, station: Station, robot: str, targets: Sequence[str]):
        super().__init__()
        plant, inspector = station.plant, station.scene_graph.model_inspector()
        model = station.robots[robot].model
        self._robot_bodies = {int(b) for b in plant.GetBodyIndices(model)}
        driver = station.scenario.robots[robot]
        self._grippers = [frozenset(int(plant.GetJointByName(j, model).child_body().index()) for j in g.joints)
                          for g in driver.grippers.values()]
        self._fingers = frozenset().union(*self._grippers)
        self._plant = plant
        self._targets = self.DeclareAbstractParameter(AbstractValue.Make(self._bodies(targets)))
        self._names = {i: plant.get_body(BodyIndex(i)).scoped_name().get_full() for i in range(plant.num_bodies())}
        bodies = {g: plant.GetBodyFromFrameId(inspector.GetFrameId(g)) for g in inspector.GetAllGeometryIds()}
        self._body_of_geometry = {g: int(body.index()) for g, body in bodies.items() if body is not None}
        self._contacts = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._mode = self.DeclareAbstractInputPort("mode", AbstractValue.Make(PlannerStatus()))
        self._first = self.DeclareAbstractState(AbstractValue.Make(None))
        self._pushes = self.DeclareAbstractState(AbstractValue.Make({}))  # target body -> (N, time) at most
        self.DeclarePerStepUnrestrictedUpdateEvent(self._check)

    def _bodies(self, instances: Sequence[str]) -> frozenset[int]:
        return frozenset(int(b) for name in instances
                         for b in self._plant.GetBodyIndices(self._plant.GetModelInstanceByName(name)))

    def set_targets(self, context: Context, instances: Sequence[str]) -> None:
        """This trial's grasp targets (model instance names): the fingers may touch these only."""
        context.get_mutable_abstract_parameter(int(self._targets)).set_value(self._bodies(instances))

    def allowed(self, context: Context, robot_body: int, other: int) -> bool:
        """Whether robot body ``robot_body`` may touch body ``other``: a finger, a grasp target."""
        return robot_body in self._fingers and other in context.get_abstract_parameter(int(self._targets)).get_value()

    def _forces(self, contacts: ContactResults) -> list[tuple[int, int, np.ndarray]]:
        """Each contact above CONTACT_FORCE: (body A, body B, the force f_A_W on A)."""
        forces = []
        for i in range(contacts.num_point_pair_contacts()):
            info = contacts.point_pair_contact_info(i)
            if np.linalg.norm(info.contact_force()) >= CONTACT_FORCE:  # contact_force() acts on body B
                forces.append((int(info.bodyA_index()), int(info.bodyB_index()), -info.contact_force()))
        for i in range(contacts.num_hydroelastic_contacts()):
            info = contacts.hydroelastic_contact_info(i)
            f_A_W = info.F_Ac_W().translational()  # on the body of geometry M
            if np.linalg.norm(f_A_W) >= CONTACT_FORCE:
                surface = info.contact_surface()
                forces.append((self._body_of_geometry[surface.id_M()], self._body_of_geometry[surface.id_N()], f_A_W))
        return forces

    def gripping(self, context: Context, body: int, force: float = 1.0) -> bool:
        """Whether both fingers of one gripper press ``body`` (a body index) with at least ``force`` N now."""
        pressing: dict[int, float] = {}
        for a, b, f_A_W in self._forces(self._contacts.Eval(context)):
            for finger, other in ((a, b), (b, a)):
                if other == body and finger in self._fingers:
                    pressing[finger] = pressing.get(finger, 0.0) + float(np.linalg.norm(f_A_W))
        return any(all(pressing.get(f, 0.0) >= force for f in fingers) for fingers in self._grippers)

    def push(self, context: Context, body: int) -> tuple[float, float] | None:
        """The largest net force (N) the robot put on ``body`` while the gripper approached it open (PRE_GRASP,
        GRASP), and when; None if it never touched it then."""
        return context.get_abstract_state(self._pushes).get_value().get(body)

    def _check(self, context: Context, state: State) -> None:
        forces = self._forces(self._contacts.Eval(context))
        mode = self._mode.Eval(context).mode
        if mode in (Mode.PRE_GRASP, Mode.GRASP):
            self._record_pushes(context, state, forces)
        if context.get_abstract_state(self._first).get_value() is not None:
            return
        for a, b, _ in forces:
            for mine, other in ((a, b), (b, a)):
                if mine in self._robot_bodies and not self.allowed(context, mine, other):
                    state.get_mutable_abstract_state(self._first).set_value(
                        Contact(self._names[mine], self._names[other], context.get_time(), mode.value))
                    return

    def _record_pushes(self, context: Context, state: State, forces: list[tuple[int, int, np.ndarray]]) -> None:
        targets = context.get_abstract_parameter(int(self._targets)).get_value()
        net: dict[int, np.ndarray] = {}
        for a, b, f_A_W in forces:
            if b in targets and a in self._robot_bodies:
                net[b] = net.get(b, 0.0) - f_A_W
            elif a in targets and b in self._robot_bodies:
                net[a] = net.get(a, 0.0) + f_A_W
        if not net:
            return
        pushes = dict(context.get_abstract_state(self._pushes).get_value())
        for body, force in net.items():
            magnitude = float(np.linalg.norm(force))
            if magnitude > pushes.get(body, (0.0, 0.0))[0]:
                pushes[body] = (magnitude, context.get_time())
        state.get_mutable_abstract_state(self._pushes).set_value(pushes)

    def first_contact(self, context: Context) -> Contact | None:
        return context.get_abstract_state(self._first).get_value()


@dataclass
class TrialRig:
    """A station with its perception, grasp transform, IK, trajectory optimisation, trajectory source and
    planner wired in one diagram, built once and reused across trials."""

    station: Station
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
    camera_pose: CameraPoseRefinement | None = None  # the plane refinement of the believed camera pose
    annotators: list[Annotate] = field(default_factory=list)
    calibration: CameraModel | None = None  # the calibrated camera perception and planning use, if any

    def believed_camera(self, root: Context) -> CameraModel:
        """The camera perception and planning use (intrinsics and the pose the robot believes), in ``root``."""
        if self.calibration is not None:
            return self.calibration
        station_context = self.diagram.GetSubsystemContext(self.station.diagram, root)
        return self.station.camera_model(self.camera, station_context).with_pose(self.believed_camera_pose(root))

    def believed_camera_pose(self, root: Context) -> RigidTransform:
        """The camera pose perception and planning use (the robot's belief, refined), in the trial's ``root``."""
        if self.calibration is not None:
            return self.calibration.X_WC
        if self.camera_pose is not None:
            return self.camera_pose.GetOutputPort("X_WC").Eval(self.diagram.GetSubsystemContext(self.camera_pose, root))
        station_context = self.diagram.GetSubsystemContext(self.station.diagram, root)
        return self.station.diagram.GetOutputPort(f"{self.camera}.X_WC_measured").Eval(station_context)


def build_trial_rig(station: Station, *, robot: str, camera: str, estimators: Sequence[PoseEstimator],
                    transform: GraspTransform, targets: Sequence[str], motion: GraspMotionOptions | None = None,
                    annotators: Sequence[Annotate] = (), look_timeout: float = 1.0,
                    reference_plane: ReferencePlane | None = None, calibration: CameraModel | None = None,
                    streamer: LeafSystem | None = None) -> TrialRig:
    """The trial diagram around ``station``: one perception block per object seen by ``camera`` (or one for
    the whole scene), ``robot`` moved by the planning blocks, and a contact monitor for which the model
    instances ``targets`` are the objects that may be grasped. The camera the robot believes in is the
    simulator's intrinsics with the pose the robot measures (``<camera>.X_WC_measured``), under realistic
    sensing refined from a ``reference_plane`` (the floor, a table; :mod:`drake_grasp.perception.camera_pose`);
    or, given a ``calibration`` (a calibrated camera: intrinsics and extrinsics), that one throughout. A
    ``streamer`` (e.g. :class:`~drake_grasp.control.serial_link.SerialStreamer`) gets the commanded posture on its
    ``q_commanded`` input, as the real arm's microcontroller would."""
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
                                          for g, ends in layout.grippers.items()}))
    port = station.diagram.GetOutputPort
    believed = port(f"{camera}.X_WC_measured")  # the camera pose the robot believes
    if calibration is not None:
        believed = builder.AddNamedSystem("camera_calibration", ConstantValueSource(
            AbstractValue.Make(calibration.X_WC))).get_output_port()
    refinement = None
    if reference_plane is not None and calibration is None and station.scenario.sensing == "realistic":
        refinement = builder.AddNamedSystem("camera_pose", CameraPoseRefinement(camera_model, reference_plane))
        builder.Connect(port(f"{camera}.depth_image"), refinement.GetInputPort("depth_image"))
        builder.Connect(believed, refinement.GetInputPort("X_WC"))
        believed = refinement.GetOutputPort("X_WC")
    systems = []
    for i, estimator in enumerate(estimators):
        system = builder.AddNamedSystem(f"perception_{i}", PoseEstimatorSystem(estimator, camera_model))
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
    ik = builder.AddNamedSystem("ik", IkSystem(station, robot, ik_options))
    trajopt = builder.AddNamedSystem("trajectory_optimization", TrajectoryOptimizationSystem(station, robot, motion))
    source = builder.AddNamedSystem("trajectory_source", TrajectorySource(layout.home))
    builder.Connect(planner.GetOutputPort("request"), grasp_transform.GetInputPort("request"))
    builder.Connect(grasp_transform.GetOutputPort("targets"), ik.GetInputPort("targets"))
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
    return TrialRig(station, diagram, robot, camera, systems, planner, grasp_transform, ik, trajopt, source, monitor,
                    refinement, list(annotators), calibration)


@dataclass
class HandOver:
    """What became of one held object's hold: when its holder let go (None: never; a holder lets go once the
    gripper holds the object) and, for a holder that gives way (a person's hand), the push (N) that made it
    let go before the gripper had closed (None: it was not pushed out)."""

    released: float | None = None
    pushed: float | None = None

    def failure(self) -> str | None:
        """Why the hand-over failed, if it did."""
        if self.pushed is not None:
            return f"the gripper pushed the object out of its holder ({self.pushed:.0f} N at {self.released:.2f} s)"
        if self.released is None:
            return "the holder never let go: the gripper never held the object"
        return None


@dataclass
class TrialOutcome:
    """What a simulated trial leaves for its scorer: the planner's last status, the first forbidden contact
    (None: none), each hold's hand-over, and with ``keep_frames`` the annotated camera frames."""

    status: PlannerStatus
    contact: Contact | None
    frames: dict[str, np.ndarray]
    hand_overs: list[HandOver] = field(default_factory=list)

    def unfinished(self) -> tuple[str, str] | None:
        """(outcome, reason) of a trial the planner did not finish: its failure, a ``collision`` where a robot
        link touched something before the time ran out, else a ``timeout``; None when it is done."""
        if self.status.mode == Mode.FAILED:
            return self.status.failure.outcome, self.status.failure.reason
        if self.status.mode != Mode.DONE:
            if self.contact is not None:
                return "collision", str(self.contact)
            return "timeout", f"planner still in {self.status.mode.value}"
        return None


def recorded_output(trial: int, object_name: str, record: dict, frames: dict[str, np.ndarray], meshcat: Meshcat
                    ) -> Output:
    """A demo trial's campaign output: its record, its Meshcat recording and its annotated frames."""
    files: dict[str, str | np.ndarray] = {
        "recording.html" if trial == 0 else f"recording_{trial}.html": meshcat.StaticHtml()}
    for name, image in frames.items():
        files[f"frames/trial{trial}_{object_name}_{name}.png"] = image
    return Output(record, files)


class TrialRun:
    """One trial's simulation on a rig: set the world up (the pipeline's presentation), then run until the
    planner ends."""

    def __init__(self, rig: TrialRig, seed: tuple[int, int] = (0, 0)):
        """``seed``: (campaign seed, trial index), for the realistic sensor models."""
        self.rig = rig
        self.simulator = Simulator(rig.diagram)
        self.root = self.simulator.get_mutable_context()
        self.context = rig.diagram.GetMutableSubsystemContext(rig.station.diagram, self.root)
        rig.station.set_sensing_seed(self.context, seed)

    def set_task(self, task: object) -> None:
        """What the grasp transform is to grasp this trial, and how."""
        rig = self.rig
        rig.grasp_transform.set_task(rig.diagram.GetMutableSubsystemContext(rig.grasp_transform, self.root), task)

    def set_targets(self, instances: Sequence[str]) -> None:
        """The model instances the fingers may touch this trial (the rig's ``targets`` otherwise)."""
        rig = self.rig
        rig.contact_monitor.set_targets(rig.diagram.GetMutableSubsystemContext(rig.contact_monitor, self.root),
                                        instances)

    def run(self, q_home: np.ndarray, looks: list[np.ndarray], keep_frames: bool = False,
            max_time: float = MAX_SIM_TIME) -> TrialOutcome:
        """Simulate until the planner is done or failed (at most ``max_time`` s), having looked from
        ``looks`` in turn while an object was not found: the holders hand their objects over
        (:meth:`_hand_over`); the contact monitor watches every step."""
        rig, station, context = self.rig, self.rig.station, self.context
        station.initialize(context)
        planner_context = rig.diagram.GetMutableSubsystemContext(rig.planner, self.root)
        rig.planner.reset(planner_context, q_home, looks)
        self.simulator.Initialize()
        if station.visualizer is not None:
            station.visualizer.StartRecording()
        frames, drawn = {}, False
        hand_overs = [HandOver() for _ in station.holds]
        monitor_context = rig.diagram.GetSubsystemContext(rig.contact_monitor, self.root)
        while self.root.get_time() < max_time:
            self.simulator.AdvanceTo(self.root.get_time() + CHUNK)
            status = rig.planner.status(planner_context)
            if status.plan is not None and not drawn:
                # Planned: nothing reads the camera's frames any more, so it stops rendering them.
                station.diagram.GetInputPort(f"{rig.camera}.enabled").FixValue(context, [0.0])
                if station.meshcat is not None:
                    _draw_plan(station.meshcat, status, self.root.get_time())
                drawn = True
            if keep_frames and "perceived" not in frames and status.estimates:
                # The frame as the camera delivered it, drawn with the pose the robot believed it was taken from.
                image = station.diagram.GetOutputPort(f"{rig.camera}.rgb_image").Eval(context).data[:, :, :3].copy()
                camera = rig.believed_camera(self.root)
                for annotate, estimate in zip(rig.annotators, status.estimates):
                    image = annotate(image, estimate, camera)
                frames["perceived"] = image
            self._hand_over(status, hand_overs, monitor_context)
            if status.mode in (Mode.DONE, Mode.FAILED):
                break
        if station.visualizer is not None:
            station.visualizer.StopRecording()
            station.visualizer.PublishRecording()
        if keep_frames:
            frames["final"] = station.render(rig.camera, context)["rgb"]
        return TrialOutcome(status, rig.contact_monitor.first_contact(monitor_context), frames, hand_overs)

    def _hand_over(self, status: PlannerStatus, hand_overs: list[HandOver], monitor_context: Context) -> None:
        """Play the holders: each lets go once a closed gripper holds its object (a person feels the pull); a
        holder that gives way at ``yields_at`` N lets go when the open gripper pushes the object harder."""
        station, monitor, t = self.rig.station, self.rig.contact_monitor, self.root.get_time()
        for index, (hold, hand_over) in enumerate(zip(station.scenario.holds, hand_overs)):
            if hand_over.released is not None:
                continue
            body = int(station.holds[index].object.body().index())
            push = monitor.push(monitor_context, body)
            if hold.yields_at is not None and push is not None and push[0] > hold.yields_at:
                hand_over.released, hand_over.pushed = t, push[0]
            elif (status.plan is not None and status.plan.release_hold and status.mode in CLOSED_MODES
                  and monitor.gripping(monitor_context, body)):
                hand_over.released = t
            if hand_over.released is not None:
                station.release(self.context, index)


def _draw_plan(meshcat: Meshcat, status: PlannerStatus, t: float) -> None:
    """Show (in the recording from time ``t``) each object frame vision estimated and each target gripper
    frame X_WG the plan grasps at."""
    plans = status.plan.info.get("plans", [status.plan])
    frames = [(f"/trial/estimated_object_{i}", e.X_WO, 0.06) for i, e in enumerate(status.estimates)
              if getattr(e, "X_WO", None) is not None]
    frames += [(f"/trial/target_gripper_{i}", p.info["X_WG"], 0.1) for i, p in enumerate(plans)]
    for path, X, length in frames:
        draw_triad(meshcat, path, length=length, radius=0.003, opacity=0.9)
        meshcat.SetProperty(path, "visible", False, 0.0)
        meshcat.SetTransform(path, X, t)
        meshcat.SetProperty(path, "visible", True, t)

