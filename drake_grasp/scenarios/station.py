"""The one station builder: scenario -> Diagram (MultibodyPlant, SceneGraph, RgbdSensors, PD drivers,
optional Meshcat). Every command, experiment, notebook and test builds its diagram here.

Exported ports (``name`` is a robot, gripper or camera name from the scenario):

* ``<camera>.rgb_image``, ``<camera>.depth_image`` (32F, metres), ``<camera>.label_image`` (held frames; with
  the scenario's ``sensing: realistic`` the colour and depth frames carry the sensor models of
  :mod:`drake_grasp.perception.sensing`), ``<camera>.X_WC`` (live), ``<camera>.X_WC_frame`` (where the held
  frames were taken: the truth, for scoring), ``<camera>.X_WC_measured`` (where the robot believes they were
  taken: from its encoders under realistic sensing, the truth under ideal), ``<camera>.X_WB_measured`` (the
  body the camera hangs from, likewise: a calibrated mount's pose on it gives the camera's);
  ``<camera>.enabled`` (in, optional: 0 stops the camera rendering; its frames go blank)
* ``<robot>.position_command`` (in), ``<robot>.velocity_command`` (in, feedforward),
  ``<robot>.acceleration_command`` (in: inverse-dynamics torques added to the PD's),
  ``<robot>.<gripper>_opening_command`` (in, metres); :meth:`Station.initialize` holds home on those nothing
  drives,
  ``<robot>.position_measured``, ``<robot>.velocity_estimated``, ``<robot>.<gripper>_opening_measured``,
  ``<robot>.state`` (as its encoders read them: a driver's ``encoder_offsets`` under realistic sensing puts each
  posture joint's reading off by the robot's own offset less what its ``encoder_calibration`` takes off,
  ``Station.encoder_offsets``; the truth otherwise)
* ``body_poses``, ``query_object``, ``contact_results``
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue, Value
from pydrake.geometry import (
    CollisionFilterDeclaration,
    DepthRenderCamera,
    GeometrySet,
    MakeRenderEngineVtk,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    RenderCameraCore,
    RenderEngineVtkParams,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import Body, Frame, ModelInstanceIndex, MultibodyConstraintId
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, InputPort, LeafSystem, OutputPort
from pydrake.systems.primitives import Adder, ConstantVectorSource, ZeroOrderHold
from pydrake.systems.sensors import CameraConfig, RgbdSensor

from drake_grasp.control.drivers import RobotDriver
from drake_grasp.control.joint_pd import (
    RobotLayout,
    RobotStateDemux,
    add_robot_drivers,
    command_defaults,
    configure_robot,
)
from drake_grasp.errors import UserError
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.sensing import KinematicCameraPose, NoisyImage, encoder_offsets, set_sensing_seed
from drake_grasp.profiling import Stopwatch
from drake_grasp.scenarios.scenario import Hold, Scenario, package_map

PARKING = np.array([-1.2, 1.6, 0.1])  # m in W: on the floor, out of every shipped camera's view and robot's reach


@dataclass
class HoldWeld:
    """A scenario's Hold as built: the object's frame welded at the holder frame by a constraint that the planner may
    release."""

    constraint: MultibodyConstraintId
    holder: Frame
    object: Frame
    X_HO: RigidTransform


@dataclass
class Station:
    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    scenario: Scenario
    robots: dict[str, RobotLayout]
    cameras: dict[str, CameraConfig]
    holds: list[HoldWeld] = field(default_factory=list)
    meshcat: Meshcat | None = None
    visualizer: MeshcatVisualizer | None = None
    stopwatch: Stopwatch = field(default_factory=Stopwatch)  # its cameras' and sensor models' seconds
    # How far each joint's reading of its robots is off (by index in the plant's positions): the encoder's own
    # offset less the driver's calibration of it. The readings carry it under realistic sensing.
    encoder_offsets: dict[int, float] = field(default_factory=dict)

    # Every method takes the station diagram's own context: the root context when the station is simulated
    # alone, ``station.diagram.GetMyMutableContextFromRoot(root)`` when it is part of a larger diagram.

    def plant_context(self, context: Context) -> Context:
        return self.diagram.GetMutableSubsystemContext(self.plant, context)

    def initialize(self, context: Context) -> None:
        """Lock each holder's joints where they stand, put each held object at its holder frame, and hold each
        robot's home posture on the command inputs nothing drives (:func:`command_defaults`)."""
        for name, layout in self.robots.items():
            for suffix, value in command_defaults(layout).items():
                port = self.diagram.GetInputPort(f"{name}.{suffix}")
                if not port.HasValue(context):
                    port.FixValue(context, value)
        plant_context = self.plant_context(context)
        for hold in self.holds:
            holder_model = hold.holder.model_instance()
            for index in self.plant.GetJointIndices(holder_model):
                joint = self.plant.get_joint(index)
                if joint.num_velocities() > 0:
                    joint.Lock(plant_context)
            body = hold.object.body()
            X_WO = hold.holder.CalcPoseInWorld(plant_context) @ hold.X_HO
            X_BO = hold.object.GetFixedPoseInBodyFrame()
            self.plant.SetFreeBodyPose(plant_context, body, X_WO @ X_BO.inverse())
            self.plant.SetConstraintActiveStatus(plant_context, hold.constraint, True)

    def release(self, context: Context, index: int = 0) -> None:
        """Let go of held object ``index``: the holder stops holding, and from now on the object collides with
        it (a lift through a clamp or a hand's fingers pulls the object against them). Pairs of their shapes
        that overlap as it lets go (the fingertips of a pinch, which open) stay apart."""
        hold = self.holds[index]
        self.plant.SetConstraintActiveStatus(self.plant_context(context), hold.constraint, False)
        scene_graph_context = self.diagram.GetMutableSubsystemContext(self.scene_graph, context)
        query = self.scene_graph.get_query_output_port().Eval(scene_graph_context)
        declaration = CollisionFilterDeclaration()
        for a in self.plant.GetCollisionGeometriesForBody(hold.object.body()):
            for b in _geometries(self.plant, hold.holder.model_instance()):
                if query.ComputeSignedDistancePairClosestPoints(a, b).distance >= 0.0:
                    declaration.AllowBetween(GeometrySet(a), GeometrySet(b))
        self.scene_graph.collision_filter_manager(scene_graph_context).Apply(declaration)

    def camera_model(self, name: str, context: Context, held: bool = False) -> CameraModel:
        """Intrinsics and the current pose X_WC of camera ``name`` (``held``: the pose its held frames were
        taken from)."""
        color, _ = self.cameras[name].MakeCameras()
        # A copy: Eval hands back the port's cache entry, which the next change of the context rewrites.
        X_WC = RigidTransform(self.diagram.GetOutputPort(f"{name}.X_WC_frame" if held else f"{name}.X_WC").Eval(context))
        return CameraModel.from_camera_info(color.core().intrinsics(), X_WC)

    def camera_body(self, name: str) -> Body:
        """The body camera ``name`` hangs from (the world's for a camera fixed in it)."""
        base = self.cameras[name].X_PB.base_frame or "world"
        return self.plant.world_body() if base == "world" else _frame(
            self.plant, base, f"cameras.{name}.X_PB.base_frame", "station").body()

    def render(self, name: str, context: Context, kinds: tuple[str, ...] = ("rgb", "depth", "label")
               ) -> dict[str, np.ndarray]:
        """Render camera ``name`` now, at ``context``'s poses (no frame-rate hold): ``{"rgb": HxWx3 uint8,
        "depth": HxW float32 metres, "label": HxW int16}`` for the images the camera makes, of ``kinds``."""
        sensor: RgbdSensor = self.diagram.GetSubsystemByName(f"rgbd_sensor_{name}")
        sensor_context = self.diagram.GetSubsystemContext(sensor, context)
        config = self.cameras[name]
        images = {}
        if config.rgb and "rgb" in kinds:
            images["rgb"] = sensor.color_image_output_port().Eval(sensor_context).data[:, :, :3].copy()
        if config.depth and "depth" in kinds:
            images["depth"] = sensor.depth_image_32F_output_port().Eval(sensor_context).data[:, :, 0].copy()
        if config.label and "label" in kinds:
            images["label"] = sensor.label_image_output_port().Eval(sensor_context).data[:, :, 0].copy()
        return images

    def render_depth_as(self, name: str, context: Context, camera: CameraModel) -> np.ndarray:
        """A depth image (HxW float32 metres) of ``context``'s scene through ``camera`` (intrinsics and X_WC: a
        camera as believed, not the simulator's), with camera ``name``'s renderer and depth range."""
        _, depth = self.cameras[name].MakeCameras()
        core = depth.core()
        believed = DepthRenderCamera(RenderCameraCore(core.renderer_name(), camera.camera_info(), core.clipping(),
                                                      RigidTransform()),
                                     depth.depth_range())
        scene_graph_context = self.diagram.GetSubsystemContext(self.scene_graph, context)
        query = self.scene_graph.get_query_output_port().Eval(scene_graph_context)
        return query.RenderDepthImage(believed, self.scene_graph.world_frame_id(), camera.X_WC).data[:, :, 0].copy()

    def fixture_top(self, context: Context, fixture: str) -> RigidTransform:
        """X_WT of a fixture's ``top`` frame (a table's or bench's top surface) in the plant: the truth, for laying
        a scene and scoring (pose-class decides on a measured table; grasp-rectangle still reads its bench here)."""
        plant = self.plant
        return plant.GetFrameByName("top", plant.GetModelInstanceByName(fixture)).CalcPoseInWorld(
            self.plant_context(context))

    def object_body(self, name: str) -> Body:
        """The body of free object ``name``: its link ``body`` (the shipped objects'), or its only link (a user's
        SDF file)."""
        plant = self.plant
        instance = plant.GetModelInstanceByName(name)
        if plant.HasBodyNamed("body", instance):
            return plant.GetBodyByName("body", instance)
        bodies = [plant.get_body(i) for i in plant.GetBodyIndices(instance)]
        if len(bodies) != 1:
            raise UserError(f"object {name}: {len(bodies)} links ({', '.join(b.name() for b in bodies)}); an object "
                            "to pick is one link, or names the one to hold 'body'")
        return bodies[0]

    def place_objects(self, context: Context, names: tuple[str, ...], poses: dict[str, RigidTransform]) -> None:
        """Each free object of ``names`` (:meth:`object_body`) at its pose in ``poses``, the others parked (each
        its own spot on the floor, out of every shipped camera's view and robot's reach), all at rest."""
        plant, plant_context = self.plant, self.plant_context(context)
        for k, name in enumerate(names):
            body = self.object_body(name)
            plant.SetFreeBodyPose(plant_context, body, poses.get(name, parking(k)))
            plant.SetFreeBodySpatialVelocity(plant_context, body, SpatialVelocity(np.zeros(3), np.zeros(3)))

    def set_sensing_seed(self, context: Context, seed: tuple[int, int]) -> None:
        """Seed the realistic sensor models for one trial (no effect under ideal sensing)."""
        set_sensing_seed(self.diagram, context, seed)

    def simulator(self) -> tuple[Simulator, Context]:
        simulator = Simulator(self.diagram)
        context = simulator.get_mutable_context()
        self.initialize(context)
        simulator.Initialize()
        return simulator, context


class _CameraPose(LeafSystem):
    """X_WB of the sensor body -> X_WC = X_WB X_BC of its colour camera."""

    def __init__(self, X_BC: RigidTransform):
        super().__init__()
        self._X_BC = X_BC
        self._X_WB = self.DeclareAbstractInputPort("X_WB", Value(RigidTransform()))
        self.DeclareAbstractOutputPort(
            "X_WC", lambda: Value(RigidTransform()),
            lambda context, output: output.set_value(self._X_WB.Eval(context) @ self._X_BC),
        )


class _Shutter(LeafSystem):
    """A camera's image (rendered, through its sensor model if any) to its frame hold while ``enabled``
    (default: unconnected), a blank image otherwise, without rendering or sensing: a trial that has seen what
    it needs stops paying for frames."""

    def __init__(self, model: AbstractValue, stopwatch: Stopwatch):
        super().__init__()
        self._stopwatch = stopwatch
        self._blank = model.Clone()
        self._image = self.DeclareAbstractInputPort("image", model)
        self._enabled = self.DeclareVectorInputPort("enabled", 1)
        self.DeclareAbstractOutputPort("image", lambda: model.Clone(), self._calc)

    def _calc(self, context: Context, output: AbstractValue) -> None:
        open_ = not self._enabled.HasValue(context) or self._enabled.Eval(context)[0] > 0.5
        if not open_:
            output.SetFrom(self._blank)
            return
        with self._stopwatch.measure("render"):  # the camera renders when its image is pulled (less a sensor model's own)
            output.SetFrom(self._image.EvalAbstract(context))


def parking(k: int) -> RigidTransform:
    """The ``k``-th spot where a free object waits out of the scene: on the floor, 0.3 m apart from PARKING."""
    return RigidTransform(PARKING + [0.3 * k, 0.0, 0.0])


def build_station(scenario: Scenario, *, meshcat: Meshcat | None = None, source: str = "scenario") -> Station:
    """Build the simulated station of ``scenario``; ``source`` names the scenario in error messages."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    parser = Parser(plant)
    parser.package_map().AddMap(package_map())
    try:
        ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant, parser)
    except RuntimeError as e:
        raise UserError(f"{source}: directives: {str(e).splitlines()[0]}") from None
    for name, driver in scenario.robots.items():
        if not plant.HasModelInstanceNamed(driver.model):
            raise UserError(f"{source}: 'robots.{name}.model': no model instance '{driver.model}'")
        if driver.gravity_compensated:
            plant.set_gravity_enabled(plant.GetModelInstanceByName(driver.model), False)
    holds = [_add_hold(plant, i, hold, source) for i, hold in enumerate(scenario.holds)]
    plant.Finalize()
    for hold in holds:
        _exclude_collisions(plant, scene_graph, hold.holder.model_instance(), hold.object.body())

    robots: dict[str, RobotLayout] = {}
    encoders: dict[int, float] = {}  # the robots' encoder offsets by position (read under realistic sensing)
    for name, driver in scenario.robots.items():
        layout = configure_robot(plant, name, driver, source)
        robots[name] = layout
        commands = add_robot_drivers(builder, plant, layout)
        state = plant.get_state_output_port(layout.model)
        offsets = _calibrated_offsets(plant, layout, driver, source) if driver.encoder_offsets else {}
        encoders.update(offsets)
        if offsets and scenario.sensing == "realistic":
            commands["position_command"], state = _add_encoders(builder, plant, layout, offsets,
                                                                commands["position_command"])
        for suffix, port in commands.items():
            builder.ExportInput(port, f"{name}.{suffix}")
        demux = builder.AddNamedSystem(
            f"{name}_state",
            RobotStateDemux(layout, plant.num_positions(layout.model), plant.num_velocities(layout.model)),
        )
        builder.Connect(state, demux.get_input_port())
        builder.ExportOutput(demux.GetOutputPort("position"), f"{name}.position_measured")
        builder.ExportOutput(demux.GetOutputPort("velocity"), f"{name}.velocity_estimated")
        for gripper in layout.grippers:
            builder.ExportOutput(demux.GetOutputPort(f"{gripper}_opening"), f"{name}.{gripper}_opening_measured")
        builder.ExportOutput(state, f"{name}.state")

    cameras: dict[str, CameraConfig] = {}
    stopwatch = Stopwatch()
    for name, config in scenario.cameras.items():
        config.name = name
        _add_camera(builder, plant, scene_graph, name, config, source, scenario.sensing == "realistic", stopwatch,
                    encoders)
        cameras[name] = config

    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, MeshcatVisualizerParams(delete_on_initialization_event=False)
        )
    diagram = builder.Build()
    diagram.set_name("station")
    return Station(diagram, plant, scene_graph, scenario, robots, cameras, holds, meshcat, visualizer, stopwatch,
                   encoders)


def _calibrated_offsets(plant: MultibodyPlant, layout: RobotLayout, driver: RobotDriver, source: str
                       ) -> dict[int, float]:
    """How far each posture joint of a robot reads off (by position): its encoder's own offset
    (``perception.sensing.encoder_offsets`` of the driver's ``encoder_seed``) less the offset its driver's
    ``encoder_calibration`` measured."""
    joints = {j: plant.GetJointByName(j, layout.model) for j in layout.posture_joints}
    unknown = sorted(set(driver.encoder_calibration) - set(joints))
    if unknown:
        raise UserError(f"{source}: 'robots.{layout.name}.encoder_calibration': no posture joint '{unknown[0]}' "
                        f"(joints: {', '.join(joints)})")
    offsets = encoder_offsets(list(joints.values()), driver.encoder_seed)
    for name, measured in driver.encoder_calibration.items():
        start = joints[name].position_start()
        if start in offsets:
            offsets[start] -= float(measured)
    return offsets


def _add_encoders(builder: DiagramBuilder, plant: MultibodyPlant, layout: RobotLayout, offsets: dict[int, float],
                  position_command: InputPort) -> tuple[InputPort, OutputPort]:
    """A robot's encoders off by its ``offsets`` (by position: ``perception.sensing.encoder_offsets``), between
    the plant and the robot's command and readings: the posture command goes to the drivers'
    ``position_command`` less the offsets (the PD servos what the encoders read), and the model's state is read
    plus them. Returns the command input and the measured state."""
    posture = np.array([offsets.get(plant.GetJointByName(j, layout.model).position_start(), 0.0)
                        for j in layout.posture_joints])
    state = np.zeros(plant.num_positions(layout.model) + plant.num_velocities(layout.model))
    state[layout.position_slices[layout.posture_actuator_indices()]] = posture
    command = builder.AddNamedSystem(f"{layout.name}_encoder_command", Adder(2, len(posture)))
    builder.Connect(builder.AddNamedSystem(f"{layout.name}_encoder_correction", ConstantVectorSource(-posture))
                    .get_output_port(), command.get_input_port(1))
    builder.Connect(command.get_output_port(), position_command)
    reading = builder.AddNamedSystem(f"{layout.name}_encoder_reading", Adder(2, len(state)))
    builder.Connect(plant.get_state_output_port(layout.model), reading.get_input_port(0))
    builder.Connect(builder.AddNamedSystem(f"{layout.name}_encoder_offsets", ConstantVectorSource(state))
                    .get_output_port(), reading.get_input_port(1))
    return command.get_input_port(0), reading.get_output_port()


def _add_camera(builder: DiagramBuilder, plant: MultibodyPlant, scene_graph: SceneGraph, name: str,
                config: CameraConfig, source: str, realistic: bool, stopwatch: Stopwatch,
                encoders: dict[int, float]) -> None:
    """An RgbdSensor for ``config`` (rendered by RenderEngineVtk) whose images are sampled and held at
    ``config.fps``, as a real camera's frames are (ApplyCameraConfig would also publish them over LCM);
    exported as ``<name>.rgb_image`` / ``.depth_image`` / ``.label_image``, its pose as ``<name>.X_WC`` (live)
    and ``<name>.X_WC_frame`` (held with the frames)."""
    key = f"cameras.{name}"
    if not config.fps > 0:
        raise UserError(f"{source}: '{key}.fps' must be positive (got {config.fps})")
    if not scene_graph.HasRenderer(config.renderer_name):
        params = config.renderer_class
        if isinstance(params, str):
            if params not in ("", "RenderEngineVtk"):
                raise UserError(f"{source}: '{key}.renderer_class': only RenderEngineVtk is supported (got '{params}')")
            params = RenderEngineVtkParams()
        if not isinstance(params, RenderEngineVtkParams):
            raise UserError(f"{source}: '{key}.renderer_class': only RenderEngineVtk is supported")
        params.default_clear_color = config.background.rgba[:3]
        try:
            scene_graph.AddRenderer(config.renderer_name, MakeRenderEngineVtk(params))
        except RuntimeError as error:  # the renderer takes every geometry registered so far
            missing = re.match(r"OBJ has no normals: (.+)", str(error))
            if missing is None:
                raise
            raise UserError(f"{missing.group(1)}: an OBJ mesh without vertex normals ('vn' lines), which the "
                            f"renderer of {key} needs ({source}): export the mesh with normals") from error
    base = config.X_PB.base_frame or "world"
    frame = plant.world_frame() if base == "world" else _frame(plant, base, f"{key}.X_PB.base_frame", source)
    try:
        color, depth = config.MakeCameras()
    except RuntimeError as e:
        raise UserError(f"{source}: '{key}': {str(e).splitlines()[0]}") from None
    X_BodyS = frame.GetFixedPoseInBodyFrame() @ config.X_PB.GetDeterministicValue()
    sensor = builder.AddNamedSystem(
        f"rgbd_sensor_{name}",
        RgbdSensor(plant.GetBodyFrameIdOrThrow(frame.body().index()), X_BodyS, color, depth),
    )
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    ports = {"rgb_image": (config.rgb, sensor.color_image_output_port()),
             "depth_image": (config.depth, sensor.depth_image_32F_output_port()),
             "label_image": (config.label, sensor.label_image_output_port())}
    shutters = 0
    for kind, (enabled, port) in ports.items():
        if enabled:
            frame_source = port
            if realistic and kind != "label_image":
                noise = builder.AddNamedSystem(f"{name}_{kind}_sensor", NoisyImage(
                    kind.split("_")[0], port.Allocate(), config.fps, config.capture_offset, stopwatch))
                builder.Connect(frame_source, noise.get_input_port())
                frame_source = noise.get_output_port()
            # Last before the hold: a closed shutter neither renders nor runs the sensor model.
            shutter = builder.AddNamedSystem(f"{name}_{kind}_shutter", _Shutter(port.Allocate(), stopwatch))
            builder.Connect(frame_source, shutter.GetInputPort("image"))
            if shutters == 0:
                builder.ExportInput(shutter.GetInputPort("enabled"), f"{name}.enabled")
            else:
                builder.ConnectInput(f"{name}.enabled", shutter.GetInputPort("enabled"))
            shutters += 1
            frame_source = shutter.get_output_port()
            hold = builder.AddNamedSystem(f"{name}_{kind}_hold", ZeroOrderHold(
                period_sec=1.0 / config.fps, abstract_model_value=port.Allocate(), offset_sec=config.capture_offset))
            builder.Connect(frame_source, hold.get_input_port())
            builder.ExportOutput(hold.get_output_port(), f"{name}.{kind}")
    pose = builder.AddNamedSystem(f"{name}_pose", _CameraPose(config.X_BC.GetDeterministicValue()))
    builder.Connect(sensor.body_pose_in_world_output_port(), pose.get_input_port())
    builder.ExportOutput(pose.get_output_port(), f"{name}.X_WC")
    # The pose the held frames were taken from (a moving camera's frames lag its live pose).
    held_pose = builder.AddNamedSystem(f"{name}_X_WC_hold", ZeroOrderHold(
        period_sec=1.0 / config.fps, abstract_model_value=pose.get_output_port().Allocate(),
        offset_sec=config.capture_offset))
    builder.Connect(pose.get_output_port(), held_pose.get_input_port())
    builder.ExportOutput(held_pose.get_output_port(), f"{name}.X_WC_frame")
    if not realistic:
        builder.ExportOutput(held_pose.get_output_port(), f"{name}.X_WC_measured")
        body = builder.AddNamedSystem(f"{name}_body_pose", _CameraPose(X_BodyS.inverse()))
        builder.Connect(sensor.body_pose_in_world_output_port(), body.get_input_port())
        held_body = builder.AddNamedSystem(f"{name}_X_WB_hold", ZeroOrderHold(
            period_sec=1.0 / config.fps, abstract_model_value=body.get_output_port().Allocate(),
            offset_sec=config.capture_offset))
        builder.Connect(body.get_output_port(), held_body.get_input_port())
        builder.ExportOutput(held_body.get_output_port(), f"{name}.X_WB_measured")
        return
    # The robot's own idea of where the frame was taken: its encoders (held with the frames) and kinematics.
    held_state = builder.AddNamedSystem(f"{name}_encoders_hold", ZeroOrderHold(
        period_sec=1.0 / config.fps, vector_size=plant.num_multibody_states(), offset_sec=config.capture_offset))
    builder.Connect(plant.get_state_output_port(), held_state.get_input_port())
    measured = builder.AddNamedSystem(f"{name}_kinematic_pose", KinematicCameraPose(
        plant, frame.body(), X_BodyS @ config.X_BC.GetDeterministicValue(), encoders))
    builder.Connect(held_state.get_output_port(), measured.get_input_port())
    builder.ExportOutput(measured.GetOutputPort("X_WC"), f"{name}.X_WC_measured")
    builder.ExportOutput(measured.GetOutputPort("X_WB"), f"{name}.X_WB_measured")


def _has_frame(plant: MultibodyPlant, scoped_name: str) -> bool:
    if scoped_name == "world":
        return True
    model, _, frame = scoped_name.rpartition("::")
    return bool(model) and plant.HasModelInstanceNamed(model) and plant.HasFrameNamed(
        frame, plant.GetModelInstanceByName(model))


def _frame(plant: MultibodyPlant, scoped_name: str, key: str, source: str) -> Frame:
    if not _has_frame(plant, scoped_name):
        raise UserError(f"{source}: '{key}': no frame '{scoped_name}' (write it as model::frame)")
    model, _, frame = scoped_name.rpartition("::")
    return plant.GetFrameByName(frame, plant.GetModelInstanceByName(model))


def _add_hold(plant: MultibodyPlant, i: int, hold: Hold, source: str) -> HoldWeld:
    holder = _frame(plant, hold.holder_frame, f"holds[{i}].holder_frame", source)
    obj = _frame(plant, hold.object_frame, f"holds[{i}].object_frame", source)
    X_HO = hold.X_HO.GetDeterministicValue()
    constraint = plant.AddWeldConstraint(
        holder.body(), holder.GetFixedPoseInBodyFrame() @ X_HO, obj.body(), obj.GetFixedPoseInBodyFrame()
    )
    return HoldWeld(constraint, holder, obj, X_HO)


def _geometries(plant: MultibodyPlant, model: ModelInstanceIndex) -> list:
    """The collision geometries of a model instance's bodies."""
    return [g for i in plant.GetBodyIndices(model) for g in plant.GetCollisionGeometriesForBody(plant.get_body(i))]


def _exclude_collisions(plant: MultibodyPlant, scene_graph: SceneGraph, holder: ModelInstanceIndex, body: Body) -> None:
    """The held object does not collide with its holder's links while held (see :meth:`Station.release`)."""
    declaration = CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet(_geometries(plant, holder)), GeometrySet(plant.GetCollisionGeometriesForBody(body)))
    scene_graph.collision_filter_manager().Apply(declaration)
