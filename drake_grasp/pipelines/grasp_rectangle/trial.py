"""The grasp-rectangle pipeline end to end (low-cost 5-DOF arm, paper 002); one trial is a pure function of
(trial spec, seed).

One of the paper's objects lies on the bench in front of the arm, anywhere in its reach (the screwdriver by its
handle), at any yaw. The overhead
camera (105 cm above, colour and depth, realistic sensing) sees it; the network's rectangles are the perception
block's detection (:class:`~drake_grasp.perception.grasp_rectangles.RectangleGraspDetector`, within the reachable
bench as the calibrated camera sees it); the deprojection is the grasp transform
(:class:`RectangleGraspTransform`: centre and depth through the calibrated K and X_WC, theta to the wrist's yaw,
the opening in pixels to millimetres); the shared IK (five joints: position, a vertical approach within 15 deg, the
closing direction) and trajectory blocks plan the paper's task flow:

HOME -> GET-POSE -> PRE-PICK (5 cm above, the gripper opened to the rectangle's width) -> PICK (straight down,
close) -> POST-PICK (lift, check the fingers hold something) -> DROP (carry to the fixed drop place, open) -> HOME
AGAIN, the planner's modes HOME, GET_POSE, PRE_GRASP, GRASP + CLOSE, LIFT, PLACE + OPEN and RETURN.

The robot knows its bench as its calibration measured it (``table.json`` beside the camera file: the board laid
on the bench at ruled marks; the reachable region and the drop place are on it), its calibrated camera and its
gripper; nothing of the object. The planning scene holds the robot as measured and the bench (the robot is
bolted to it); the simulator's ground truth only places the object and scores the trial: success is the object
resting on the bench, its nearest point within DROP_TOLERANCE of the drop place.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context

from drake_grasp.assets.robots import ARM5_GRIPPER
from drake_grasp.catalogue import REST_HEIGHT, SCREWDRIVER_HANDLE_X, TAPE_RADII
from drake_grasp.control.serial_link import SerialLink, SerialStreamer, SimulatedMicrocontroller, arm5_servo_limits
from drake_grasp.grasping.deprojection import DeprojectionError, TopDownGrasp, deproject
from drake_grasp.grasping.targets import GraspTarget, GraspTargets, PlanFailure, PlanRequest
from drake_grasp.grasping.transforms import pregrasp_pose, top_down
from drake_grasp.paths import models_root
from drake_grasp.perception.calibration import support_of
from drake_grasp.perception.camera import CameraModel, plane_region_mask
from drake_grasp.perception.detections import RectangleDetection
from drake_grasp.perception.grasp_rectangles import RectangleGraspDetector, RectanglePredictor, annotate
from drake_grasp.planning.grasp_motion import GraspMotionOptions, gripper_opening
from drake_grasp.planning.scene import PlanningScene
from drake_grasp.poses import rest_rotation
from drake_grasp.scenarios.scenario import Scenario, load_scenario, with_object_files, with_objects
from drake_grasp.scenarios.station import Station, build_station
from drake_grasp.trials.rig import TrialRig, build_trial_rig
from drake_grasp.trials.runner import TrialFigures, TrialRun, conclude, timing_record

SCENARIO, CAMERA, ROBOT, ARM = "arm5_bench", "overhead", "arm5", "arm"
MODELS = models_root() / "grasp_rectangle"  # the shipped network and calibrated camera
# m in bench::top: where objects are presented, in front of the arm: its shoulder axis is at x = -0.2 and a top-down
# grasp at the bench reaches 0.245-0.315 m from it (the elbow within its +-90 deg; measured with IK), so this area
# (0.26-0.31 m) leaves a margin for the grasp's own offset.
WORKSPACE_B = ((0.06, 0.10), (-0.08, 0.08))
# m along O's x: the part of an object the experimenter puts in the presentation area (the screwdriver by its handle,
# whose centre is 5.4 cm from O: with O there, the handle may lie out of reach); the others by O.
PRESENTED_PART_X = {"screwdriver": SCREWDRIVER_HANDLE_X}
ROI_MARGIN = 0.05  # m around WORKSPACE_B in which perception looks for grasps (an object's end may lie there)
TABLE_III_OBJECTS = ("screwdriver", "marker", "tape_roll", "bottle_cap", "glue_stick")  # the paper's five
# Each rests on the bench as the catalogue says (rest_rotation at yaw 0, REST_HEIGHT above the top).
DROP_B = np.array([-0.02, 0.17])  # m in bench::top: the fixed drop place, beside the workspace, in reach
DROP_HEIGHT = 0.02  # m above the pick height at which the gripper opens over the drop place
DROP_TOLERANCE = 0.04  # m: the object's nearest point rests this close to the drop place (a dropped cylinder rolls)
DROP_TURNS_DEG = (0.0, 90.0, -90.0, 45.0, -45.0)  # the wrist's turn at the drop, tried in order
MOTION = GraspMotionOptions(pregrasp_distance=0.05, retreat=0.05, lift_height=0.06, approach_clearance=0.001,
                            ik_orientation="approach_closing", hold_margin=0.001, return_home=True)
FINGERTIP = ARM5_GRIPPER["finger_x1"] - ARM5_GRIPPER["tool_x"]  # m past the tool frame along the approach
FINGERTIP_CLEARANCE = 0.004  # m above the surface beside the object that the fingertips go down to
PAD_DEPTH = 0.03  # m below the object's top that the fingertips need go at most (the pads are 4 cm long)
OPENING_MARGIN = 0.006  # m wider than the rectangle's opening that the gripper opens at PRE-PICK
# m the gripper closes past the object's width as the depth between the jaws shows it: its fingers' position gains
# (300 N/m each) make that about 1.8 N a finger, a grip that holds a 9 cm glue stick taken a little off its middle
# (4 mm let it pivot into the palm) without all the gripper's 10 N
SQUEEZE = 0.012
MAX_TIME = 25.0  # s of simulated time a trial may take


# ------------------------------------------------------------------------------------------- the station
def grasp_rectangle_station(sensing: str = "realistic", meshcat: Meshcat | None = None,
                            files: tuple[str, ...] = (), cameras: bool = True) -> tuple[Station, tuple[str, ...]]:
    """The 5-DOF arm's bench with the paper's five objects, or a user's object files (model instances named as the
    objects, a file's by its stem), and their names; without ``cameras``, none rendered."""
    scenario = load_scenario(SCENARIO)
    scenario.sensing = sensing
    if not cameras:
        scenario.cameras = {}
    if files:
        scenario, objects = with_object_files(without_own_objects(scenario), files)
    else:
        scenario, objects = with_objects(scenario, TABLE_III_OBJECTS), TABLE_III_OBJECTS
    return build_station(scenario, meshcat=meshcat, source=f"{SCENARIO} with {', '.join(objects)}"), objects


def without_own_objects(scenario: Scenario) -> Scenario:
    """``scenario`` without the paper's objects its file lays on the bench (a glue stick, for ``scene``): for a
    bench that holds other objects alone (a user's, the dataset's shapes)."""
    scenario.directives = [d for d in scenario.directives
                           if d.add_model is None or d.add_model.name not in TABLE_III_OBJECTS]
    return scenario


def bench_top(station: Station, context: Context) -> RigidTransform:
    """X_WB of the bench's top (the rig's known furniture)."""
    return station.fixture_top(context, "bench")


def resting_pose(X_WB: RigidTransform, name: str, yaw: float, xy: np.ndarray) -> RigidTransform:
    """X_WO of object ``name`` resting on the bench at bench point ``xy`` turned ``yaw`` (rad) about the vertical."""
    return X_WB @ RigidTransform(RotationMatrix.MakeZRotation(yaw) @ rest_rotation(name),
                                 [xy[0], xy[1], REST_HEIGHT[name]])


SETTLE_S = 1.5  # s an object dropped onto the bench is left to settle
DROP_GAP = 0.005  # m between the bench and a dropped object's lowest point when it is let go


@cache
def _settling(files: tuple[str, ...]) -> tuple[Station, tuple[str, ...], Simulator]:
    """A station without cameras holding ``files``' objects, and its simulator: where objects are dropped to
    settle (one a process and object set)."""
    station, objects = grasp_rectangle_station("ideal", files=files, cameras=False)
    return station, objects, Simulator(station.diagram)


def settled_pose(files: tuple[str, ...], name: str, xy: np.ndarray, yaw: float) -> RigidTransform:
    """X_WO where object ``name`` (of ``files``) comes to rest after being let go, turned ``yaw`` about the
    vertical from its file's own orientation, its centre of mass over bench point ``xy``, its lowest point DROP_GAP
    above the bench (any model works: its stable pose is the physics', not a catalogue's)."""
    station, objects, simulator = _settling(files)
    context = simulator.get_mutable_context()
    context.SetTime(0.0)
    X_WB = station.fixture_top(context, "bench")
    plant, plant_context = station.plant, station.plant_context(context)
    body = station.object_body(name)
    R_WO = X_WB.rotation() @ RotationMatrix.MakeZRotation(yaw)
    p_BCm = body.CalcCenterOfMassInBodyFrame(plant_context)
    p_WO = X_WB @ np.array([xy[0], xy[1], 0.3]) - np.append((R_WO @ p_BCm)[:2], 0.0)
    station.place_objects(context, objects, {name: RigidTransform(R_WO, p_WO)})
    query = plant.get_geometry_query_input_port().Eval(plant_context)
    inspector = query.inspector()
    bench = set(plant.GetCollisionGeometriesForBody(plant.GetBodyByName("base", plant.GetModelInstanceByName(
        "bench"))))
    own = plant.GetCollisionGeometriesForBody(body)
    gap = min(query.ComputeSignedDistancePairClosestPoints(a, b).distance for a in own for b in bench
              if inspector.GetProximityProperties(a) is not None)
    station.place_objects(context, objects, {name: RigidTransform(R_WO, p_WO - [0.0, 0.0, gap - DROP_GAP])})
    station.initialize(context)
    simulator.Initialize()
    simulator.AdvanceTo(SETTLE_S)
    return body.EvalPoseInWorld(plant_context)


def set_objects(station: Station, context: Context, poses: dict[str, RigidTransform],
                objects: tuple[str, ...] = TABLE_III_OBJECTS) -> None:
    """Each object of ``poses`` there, the others of ``objects`` parked, at rest."""
    station.place_objects(context, objects, poses)


# ------------------------------------------------------------------------------------------- grasping
def tool_height(grasp: TopDownGrasp) -> float:
    """z_W of the tool frame for ``grasp``: the fingertips FINGERTIP_CLEARANCE above the surface beside the object,
    or PAD_DEPTH below a taller object's top."""
    return max(grasp.support_height + FINGERTIP_CLEARANCE, grasp.top_height - PAD_DEPTH) + FINGERTIP


@dataclass
class RectangleTask:
    """A trial's task: the model instance the fingers may touch (the contact monitor's, not the planner's: the
    planning scene has no object in it) and the drop place (W)."""

    object: str
    drop_W: np.ndarray


class RectangleGraspTransform:
    """Grasp-rectangle's grasp-transform block: each detected rectangle (best first), deprojected
    (:func:`~drake_grasp.grasping.deprojection.deproject`), is a top-down grasp at its centre on the object's
    top, closing along its theta (either way round: the gripper is symmetric), the gripper opened to its opening
    at PRE-PICK, dropped over the drop place. Rectangles wider than the gripper opens are skipped, and said."""

    def __init__(self, planning: PlanningScene, objects: tuple[str, ...]):
        self._planning = planning  # its belief: the robot as measured; no object (the planners leave them be)
        set_objects(planning.station, planning.belief, {}, objects)
        self._widest = gripper_opening(planning.station, ROBOT, "gripper")

    def targets(self, request: PlanRequest, task: RectangleTask) -> GraspTargets | PlanFailure:
        if task is None:
            return PlanFailure("planning_failed", "no task: set one with TrialRun.set_task")
        detection: RectangleDetection = request.detections[0]
        self._planning.believe_robot(ROBOT, request.q_robot)
        alternatives, skipped = [], []
        for k, rectangle in enumerate(detection.rectangles):
            try:
                grasp = deproject(rectangle, request.depth, request.camera)
            except DeprojectionError as e:
                skipped.append(f"rectangle {k}: {e}")
                continue
            if grasp.opening > self._widest:
                skipped.append(f"rectangle {k}: opening {grasp.opening * 1000:.0f} mm, the gripper "
                               f"{self._widest * 1000:.0f} mm")
                continue
            z = tool_height(grasp)
            open_width = min(self._widest, grasp.opening + OPENING_MARGIN)
            close_width = 0.0 if grasp.width is None else max(0.0, grasp.width - SQUEEZE)
            for turn in (0.0, np.pi):
                X_WG = RigidTransform(top_down(grasp.yaw + turn, closing="along"), [grasp.p_W[0], grasp.p_W[1], z])
                places = tuple(RigidTransform(top_down(grasp.yaw + turn + np.radians(d), closing="along"),
                                              [task.drop_W[0], task.drop_W[1], z + DROP_HEIGHT])
                               for d in DROP_TURNS_DEG)
                alternatives.append({ARM: GraspTarget(
                    ARM, X_WG, pregrasp_pose(X_WG, MOTION.pregrasp_distance), task.object,
                    info={"rectangle": k}, X_WG_places=places,
                    close_width=close_width, open_width=open_width)})
        if not alternatives:
            return PlanFailure("unreachable", "no rectangle to grasp: " + "; ".join(skipped))
        return GraspTargets(self._planning.believed_positions(), [alternatives], preferred=ARM,
                            info={"skipped": skipped})


# ------------------------------------------------------------------------------------------- the rig
SIMULATED = "simulated"  # the serial option that streams to a simulated microcontroller on a pty
STREAM_PERIOD = 0.05  # s of simulation time between the joint angles sent over the serial link (20 Hz)


@dataclass
class GraspRectangleRig:
    trial: TrialRig
    detector: RectangleGraspDetector
    X_WB: RigidTransform  # the bench's top, the truth: where the experimenter lays objects, and the score
    X_WB_measured: RigidTransform  # as the calibration measured it: what the robot decides on
    objects: tuple[str, ...]  # the objects on the rig (model instances)
    streamer: SerialStreamer | None = None  # streams the commanded joint angles over the serial link
    microcontroller: SimulatedMicrocontroller | None = None  # the far end of a simulated link

    @property
    def station(self) -> Station:
        return self.trial.station

    def serial_counts(self) -> tuple[int, int]:
        """(frames acknowledged, sends failed) over the link so far; (0, 0) without one."""
        if self.streamer is None:
            return 0, 0
        return self.streamer.link.frames_acked, len(self.streamer.failures)


def shipped_camera() -> CameraModel:
    """The overhead camera as calibrated (``drake-grasp calibrate arm5_bench --camera overhead``), shipped."""
    return CameraModel.from_yaml(MODELS / "camera.yaml")


def measured_bench(camera_file: str | Path | None = None) -> RigidTransform:
    """X_WB of the bench's top as the calibration beside ``camera_file`` (the shipped one by default) measured it."""
    return support_of(camera_file or MODELS / "camera.yaml")


def make_rig(predictor: RectanglePredictor, camera: CameraModel, X_WB_measured: RigidTransform,
             sensing: str = "realistic", meshcat: Meshcat | None = None, serial: str | None = None,
             files: tuple[str, ...] = ()) -> GraspRectangleRig:
    """The trial rig: the station (with the paper's objects, or ``files``'), ``predictor`` as the perception
    block's network, the calibrated ``camera`` and the bench as measured; with ``serial`` (a port URL, or
    SIMULATED) the commanded joint angles streamed over the serial link as they are played."""
    station, objects = grasp_rectangle_station(sensing, meshcat, files)
    X_WB = bench_top(station, station.diagram.CreateDefaultContext())
    detector = RectangleGraspDetector(predictor, roi=plane_region_mask(camera, X_WB_measured, WORKSPACE_B,
                                                                       ROI_MARGIN))
    streamer = microcontroller = None
    if serial is not None:
        limits = arm5_servo_limits()
        if serial == SIMULATED:
            microcontroller = SimulatedMicrocontroller(limits)
        streamer = SerialStreamer(SerialLink(microcontroller.port if microcontroller else serial, limits),
                                  STREAM_PERIOD)
    planning = PlanningScene(station)
    rig = build_trial_rig(planning, robot=ROBOT, camera=CAMERA, estimators=[detector],
                          transform=RectangleGraspTransform(planning, objects), targets=objects, motion=MOTION,
                          annotators=[annotate], look_timeout=1.0, calibration=camera, streamer=streamer)
    return GraspRectangleRig(rig, detector, X_WB, X_WB_measured, objects, streamer, microcontroller)


@cache
def grasp_rectangle_rig(sensing: str = "realistic", meshcat: Meshcat | None = None, camera_file: str | None = None,
                        checkpoint: str | None = None, serial: str | None = None,
                        files: tuple[str, ...] = ()) -> GraspRectangleRig:
    """The trial rig with the shipped (or given) calibrated camera and network checkpoint, holding the paper's
    objects or ``files``' (one per process and options: a rig is reused from trial to trial)."""
    from drake_grasp.learning.models.rectangle_predictor import SHIPPED, load_predictor

    camera = CameraModel.from_yaml(camera_file) if camera_file else shipped_camera()
    return make_rig(load_predictor(checkpoint or SHIPPED), camera, measured_bench(camera_file), sensing, meshcat,
                    serial, files)


# ------------------------------------------------------------------------------------------- one trial
@dataclass(frozen=True)
class RectangleTrialSpec:
    """One pick of the design: the object and its nominal yaw (deg; the trial adds up to 36 deg more); ``files``:
    a user's object files on the bench this run (the object is one's stem), dropped and left to settle; none: the
    paper's five, laid in their rest poses."""

    trial: int
    object: str
    yaw_deg: float
    files: tuple[str, ...] = ()

    @property
    def scenario(self) -> str:
        return SCENARIO


@dataclass
class RectangleTrialResult(TrialFigures):
    spec: RectangleTrialSpec
    seed: int
    outcome: str
    sensing: str = "realistic"
    reason: str = ""
    drop_error_mm: float | None = None  # the object's final distance from the drop place
    estimate_error_mm: float | None = None  # the grasp centre's distance from the object's axis / centre (xy)
    estimate_error_deg: float | None = None  # the closing direction against the object's across-axis direction
    open_width_mm: float | None = None  # how wide the gripper opened at PRE-PICK (the rectangle's opening + margin)
    serial_frames: int | None = None  # joint-angle frames the microcontroller acknowledged (None: no link)
    serial_failures: int | None = None  # sends that failed (each reported, the next period sends again)
    modes: list[str] = field(default_factory=list)  # the planner's modes after HOME, in order (the task flow)

    def record(self) -> dict[str, Any]:
        r = _round
        return {"trial": self.spec.trial, "seed": self.seed, "object": self.spec.object, "grasp": "top",
                "scenario": self.spec.scenario, "arm": ARM if self.planning_s is not None else None,
                "sensing": self.sensing, "outcome": self.outcome, "reason": self.reason,
                "yaw_deg": self.spec.yaw_deg, "drop_error_mm": r(self.drop_error_mm),
                "estimate_error_mm": r(self.estimate_error_mm), "estimate_error_deg": r(self.estimate_error_deg),
                "open_width_mm": r(self.open_width_mm), "serial_frames": self.serial_frames,
                "serial_failures": self.serial_failures, "perception_s": r(self.perception_s),
                "planning_s": r(self.planning_s), "modes": self.modes, **timing_record(self)}


def _round(value: float | None, digits: int = 4) -> float | None:
    return None if value is None else round(float(value), digits)


def grasp_error(X_WO: RigidTransform, name: str, p_W: np.ndarray, yaw: float,
                p_WCm: np.ndarray | None = None) -> tuple[float, float | None]:
    """How far (mm, on the bench's plane) a grasp centre lies from the object's axis (a long object: any point along
    it is a grasp), its centre (the cap) or its wall's middle circle (the tape roll), and how far (deg, modulo 180)
    its closing direction turns from across that axis (from the radius for the tape roll; the cap: 0, any
    direction closes across it). A user's object (not one of the paper's): the distance from its centre of mass
    ``p_WCm``, no angle."""
    offset = (np.asarray(p_W, float) - X_WO.translation())[:2]
    if name not in TABLE_III_OBJECTS:
        return float(np.linalg.norm((np.asarray(p_W, float) - p_WCm)[:2]) * 1000.0), None
    if name == "bottle_cap":
        return float(np.linalg.norm(offset) * 1000.0), 0.0
    if name == "tape_roll":  # taken across its wall: from the wall's middle circle, closing along the radius
        radial = np.degrees(np.arctan2(offset[1], offset[0]))
        return (float(abs(np.linalg.norm(offset) - np.mean(TAPE_RADII)) * 1000.0),
                float(abs((np.degrees(yaw) - radial + 90.0) % 180.0 - 90.0)))
    axis = X_WO.rotation().col(0 if name in ("screwdriver", "marker") else 2)[:2]
    axis = axis / np.linalg.norm(axis)
    across = np.arctan2(axis[1], axis[0]) + np.pi / 2
    turn = abs((np.degrees(yaw - across) + 90.0) % 180.0 - 90.0)
    return float(abs(axis[0] * offset[1] - axis[1] * offset[0]) * 1000.0), float(turn)


def run_trial(spec: RectangleTrialSpec, seed: int, *, keep_frames: bool = False, meshcat: Meshcat | None = None,
              sensing: str = "realistic", rig: GraspRectangleRig | None = None, serial: str | None = None
              ) -> RectangleTrialResult:
    """Run one pick of the design (see the module's docstring) on ``rig`` (default: the shipped one, streaming
    over ``serial`` when given)."""
    start = time.perf_counter()
    rig = rig or grasp_rectangle_rig(sensing, meshcat, serial=serial, files=spec.files)
    sent_before = rig.serial_counts()
    station, X_WB = rig.station, rig.X_WB
    rng = np.random.default_rng([seed, spec.trial])
    trial = TrialRun(rig.trial, (seed, spec.trial))
    xy = np.array([rng.uniform(*WORKSPACE_B[0]), rng.uniform(*WORKSPACE_B[1])])
    yaw = np.radians(spec.yaw_deg + rng.uniform(0.0, 36.0))
    xy = xy - PRESENTED_PART_X.get(spec.object, 0.0) * np.array([np.cos(yaw), np.sin(yaw)])
    X_WO = settled_pose(spec.files, spec.object, xy, yaw) if spec.files else resting_pose(X_WB, spec.object, yaw, xy)
    set_objects(station, trial.context, {spec.object: X_WO}, rig.objects)
    drop = rig.X_WB_measured @ np.array([*DROP_B, 0.0])  # the robot's drop place, on the bench as measured
    trial.set_task(RectangleTask(spec.object, drop))
    trial.set_targets([spec.object])
    outcome = trial.run(station.robots[ROBOT].home, [], keep_frames, max_time=MAX_TIME)
    status = outcome.status
    result = RectangleTrialResult(spec, seed, "planning_failed", sensing, planning_s=status.planning_wall_s,
                                  modes=[mode for mode, _ in status.history])
    if rig.streamer is not None:
        result.serial_frames, result.serial_failures = (now - before for now, before in
                                                        zip(rig.serial_counts(), sent_before))
    seen = status.estimates[0] if status.estimates else None
    if seen is not None and seen.valid:
        result.perception_s = seen.details.get("latency_s")
    if status.plan is not None:
        X_WG = status.plan.info["X_WG"]
        yaw = float(np.arctan2(X_WG.rotation().col(1)[1], X_WG.rotation().col(1)[0]))
        result.estimate_error_mm, result.estimate_error_deg = grasp_error(
            X_WO, spec.object, X_WG.translation(), yaw,
            X_WO @ station.object_body(spec.object).CalcCenterOfMassInBodyFrame(station.plant_context(trial.context)))
        result.open_width_mm = status.plan.open_width * 1000.0

    def score() -> dict[str, Any]:
        return dict(zip(("outcome", "reason", "drop_error_mm"),
                        score_drop(station, trial.context, spec.object, drop, X_WB, outcome.contact)))

    return conclude(result, outcome, score, started=start, keep_frames=keep_frames)


def drop_distance(station: Station, context: Context, name: str, drop_W: np.ndarray) -> float:
    """How far (m, on the bench's plane) object ``name``'s nearest collision geometry lies from the drop place (its
    frame is not where it was held: the screwdriver's lies 5 cm from its handle)."""
    plant = station.plant
    plant_context = station.plant_context(context)
    body = station.object_body(name)
    p_WO = body.EvalPoseInWorld(plant_context).translation()
    query = plant.get_geometry_query_input_port().Eval(plant_context)
    own = {g for g in plant.GetCollisionGeometriesForBody(body)}
    # The drop place at the object's height, so that the distance is one across the bench.
    p_WQ = np.array([drop_W[0], drop_W[1], p_WO[2]])
    distances = [d.distance for d in query.ComputeSignedDistanceToPoint(p_WQ, threshold=1.0) if d.id_G in own]
    return max(0.0, min(distances)) if distances else float(np.linalg.norm(p_WO[:2] - drop_W[:2]))


def score_drop(station: Station, context: Context, name: str, drop_W: np.ndarray, X_WB: RigidTransform, contact
               ) -> tuple[str, str, float]:
    """Outcome, reason and the object's distance (mm) from the drop place (:func:`drop_distance`): a ``collision``
    if a robot link touched anything but the object at its fingers; ``success`` when the object rests on the bench
    within DROP_TOLERANCE of the drop place."""
    body = station.object_body(name)
    p_WO = body.EvalPoseInWorld(station.plant_context(context)).translation()
    distance = drop_distance(station, context, name, drop_W)
    if contact is not None:
        return "collision", str(contact), distance * 1000.0
    height = p_WO[2] - X_WB.translation()[2]
    if height > 0.05 or height < 0.0:
        return "dropped", f"the {name} ended {100 * height:.1f} cm above the bench", distance * 1000.0
    if distance > DROP_TOLERANCE:
        return "misplaced", f"{distance * 100:.1f} cm from the drop place", distance * 1000.0
    return "success", "", distance * 1000.0
