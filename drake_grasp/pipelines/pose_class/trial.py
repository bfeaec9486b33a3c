"""The pose-class pipeline end to end (Yu et al., Sec. IV-B); one trial is a pure function of (trial spec, seed).

Objects lie on the LWA 4D's table, one or three of them, anywhere on its free area, at any yaw, under one of the
test illuminations the network never saw. The workspace camera (colour only, as the paper's) sees them through
the realistic sensor model; :class:`~drake_grasp.perception.pose_classifier.PoseClassifier` segments the frame and
classifies each segment (object and pose class), positions coming from the calibrated camera's rays and the
table plane as the calibration measured it (``table.json`` beside ``camera.yaml``: the board laid on the table and
seen by the hand-eye calibrated camera). The class-centre grasp transform (:class:`PoseClassGraspTransform`) turns the task's object into
a top-down grasp across it at the class centre's yaw, with the other objects, as perception sees them, as
obstacles; the shared grasp execution (IK, trajectories, planner) picks it, carries it to a destination and puts
it down. The simulator's ground truth (the table's pose in the plant among it) only places the objects and
scores the trial: success is the object at rest within 3 cm of the destination. Recognition (the target's class against its true class) is scored apart
from the grasp, as the paper's Table II counts them.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import Context
from shapely.geometry import MultiLineString

from drake_grasp.catalogue import (
    BOX_SIZE,
    COKE_BOTTLE_HALF_HEIGHT,
    COKE_BOTTLE_RADIUS,
    CUP_RADIUS,
    PEN_BARREL_RADIUS,
    PEN_HALF_LENGTH,
    POSE_CLASS_OBJECTS,
    REST_HEIGHT,
    SCREWDRIVER_HANDLE_RADIUS,
    SCREWDRIVER_HANDLE_X,
    STANDING_HEIGHT,
    TABLE_TOP,
)
from drake_grasp.grasping.targets import GraspTarget, GraspTargets, PlanFailure, PlanRequest
from drake_grasp.grasping.transforms import pregrasp_pose, top_down
from drake_grasp.paths import models_root
from drake_grasp.perception.calibration import support_of
from drake_grasp.perception.camera import CameraModel, plane_region_mask
from drake_grasp.perception.detections import PoseClassDetection, SceneDetection
from drake_grasp.perception.obstacles import ObstacleBox, PerceivedWorld
from drake_grasp.perception.pose_classes import CLASS_SPAN_DEG, pose_class, yaw_error_deg
from drake_grasp.perception.pose_classifier import ObjectModel, PoseClassifier, annotate, bearing_deg
from drake_grasp.perception.segmentation import ColourDictionary
from drake_grasp.planning.grasp_motion import GraspMotionOptions
from drake_grasp.planning.scene import PlanningScene
from drake_grasp.poses import rest_rotation
from drake_grasp.scenarios.illumination import under_illumination
from drake_grasp.scenarios.scenario import load_scenario, with_objects
from drake_grasp.scenarios.station import Station, build_station
from drake_grasp.trials.rig import TrialRig, build_trial_rig
from drake_grasp.trials.runner import TrialFigures, TrialRun, conclude, timing_record

SCENARIO, CAMERA, ROBOT, ARM = "lwa4d_table", "workspace", "lwa4d", "arm"
MODELS = models_root() / "pose_class"  # the shipped MPCNN, colour dictionary, calibrated camera and measured table
SHIPPED_DICTIONARY = MODELS / "dictionary.npz"  # the live pipeline's and the database's segmentation
MOTION = GraspMotionOptions(pregrasp_distance=0.10, retreat=0.10, lift_height=0.10, approach_clearance=0.001)
# m in table::top, in front of the arm, in the camera's view: where it reaches down to the table from above
# (from 30 cm in front of its base at the side, 32 cm straight ahead, out to 64 cm), with the screwdriver's
# handle 5.4 cm off its centre in any direction.
FREE_AREA = ((0.05, 0.28), (-0.16, 0.16))
YAW_REFERENCE_T = (0.14, 0.0)  # m in table::top: where the classes' yaws (from the line of sight) are world yaws
DESTINATION_T = np.array([0.05, -0.30])  # m in table::top: where the object is put down, beside the free area
PLACE_TOLERANCE = 0.03  # m from the destination (the paper's success)
PLACE_TURNS_DEG = (0.0, 45.0, -45.0, 90.0, -90.0, 135.0, -135.0, 180.0)  # the object's turns on its way there
PLACE_DROP = 0.001  # m above the grasp height at which the gripper opens: the object set down, not dropped (a
# pen dropped from 4 mm rolls off its clip, 2-3 cm)
GRASP_HEIGHT_MIN = 0.0315  # m above the table for the tool frame: the fingertips (3 cm past it) 1.5 mm over the top,
# below a pen's equator (6 mm up), where closing holds it rather than pushes it down and rides over it
SEPARATION = 0.02  # m between two objects' footprints (circles of half their length) in a scene
MAX_TIME = 30.0  # s of simulated time a trial may take (the LWA 4D's joints turn at 0.42-1.26 rad/s)
# Lying on the table (the catalogue's rests: rest_rotation, REST_HEIGHT) the objects' long axes are along the
# world's +x at yaw 0; the cup and the coke bottle may also stand upright (STANDING_HEIGHT).
# m: how wide each object is where the gripper closes across it lying down (the screwdriver at its handle); the
# gripper closes to SQUEEZE less, so a thin pen is held, not squeezed out of soft pads.
GRIP_WIDTH = {"box": BOX_SIZE[1], "screwdriver": 2 * SCREWDRIVER_HANDLE_RADIUS, "pen": 2 * PEN_BARREL_RADIUS,
              "cup": 2 * CUP_RADIUS, "coke_bottle": 2 * COKE_BOTTLE_RADIUS}
# m the gripper closes past an object's width (its fingers' position gains make that about 2 kN/m of grip): a
# pen is held gently, not squeezed out of the pads; the box (0.2 kg) is held by 10 N a finger, else it pivots
# about the fingers' line when taken off its centre (seed 2027 trials 60 and 156: 2 cm off, 2 mm squeezed).
SQUEEZE = {"box": 0.010}
SQUEEZE_DEFAULT = 0.002
PLACE_CLEARANCE = 0.01  # m between the put-down object's footprint and any other object's, as perception sees them
# m (table x, y): where the object is put down, the destination first, then ever further from it in eight directions,
# up to 1.5 cm (success is within 3 cm of it)
PLACE_SHIFTS = [(0.0, 0.0)] + [(r * np.cos(a), r * np.sin(a)) for r in (0.005, 0.01, 0.015)
                               for a in np.radians(np.arange(0.0, 360.0, 45.0))]
# rad: how far an object's yaw may be from its class centre's (half a class: a right class leaves that open), for
# the footprints the put-down keeps clear of each other; FAN_STEPS axes span it.
YAW_SPREAD = np.radians(CLASS_SPAN_DEG / 2)
FAN_STEPS = 7
# What the robot knows of each object's looks (perception.pose_class.ObjectModel): the screwdriver is found by
# its red handle, whose centre is 5.4 cm from O towards the handle's end (SCREWDRIVER_HANDLE_X; its segment's
# centroid wanders 2-3 cm with what a light lets the segmentation find: the shaft, the far marker); the box by its
# segment.
# The pen by its blue barrel (-6.4 to 2.2 cm on O's x; its centroid as seen about -1.2 cm) and, its classes
# spanning 180 deg, which end is which by the barrel's side of the segment's centroid (about +0.6 cm: the
# black cap is the wider end): 16 renders a light (ideal sensing) put the barrel's centroid 1.0-1.6 cm and the
# segment's 0-1.4 cm from O.
PEN_BARREL_X, PEN_SEGMENT_X = -0.012, 0.006
# m on O's x where the gripper takes an object, in the order to try (default: its centre): the screwdriver at its
# handle's middle, else nearer its front.
GRASP_X = {"screwdriver": (SCREWDRIVER_HANDLE_X, -0.025)}
# m: the footprints' half-lengths, the pen's and the coke bottle's their own (the others' a little longer)
HALF_LENGTH = {"box": 0.06, "screwdriver": 0.115, "pen": PEN_HALF_LENGTH, "cup": 0.07,
               "coke_bottle": COKE_BOTTLE_HALF_HEIGHT}
TABLE_II_OBJECTS = ("box", "screwdriver", "pen")


# ------------------------------------------------------------------------------------------- the station
def pose_class_station(illumination: str | None = None, sensing: str = "ideal", meshcat: Meshcat | None = None,
                       lights: str = "") -> Station:
    """The LWA 4D's table with the five pose-class objects (model instances named as the objects), the workspace
    camera lit by ``illumination`` (the scenario's own lights when None; a user's ``lights``, as
    :func:`~drake_grasp.scenarios.illumination.read_light_set` gives them, when given)."""
    scenario = load_scenario(SCENARIO)
    scenario.sensing = sensing
    if illumination is not None:
        scenario = under_illumination(scenario, CAMERA, illumination, lights)
    scenario.directives = [d for d in scenario.directives if d.add_model is None or d.add_model.name != "box"]
    return build_station(with_objects(scenario, POSE_CLASS_OBJECTS), meshcat=meshcat,
                         source=f"{SCENARIO} with the pose-class objects")


def table_top(station: Station, context: Context) -> RigidTransform:
    """X_WT of the table's top in the plant: the truth, for presenting the objects and scoring only."""
    return station.fixture_top(context, "table")


def object_pose(X_WT: RigidTransform, name: str, upright: bool, yaw: float, xy: np.ndarray) -> RigidTransform:
    """X_WO of object ``name`` resting on the table at table point ``xy`` with world yaw ``yaw`` (rad)."""
    R, height = (RotationMatrix(), STANDING_HEIGHT[name]) if upright else (rest_rotation(name), REST_HEIGHT[name])
    X_TO = RigidTransform(RotationMatrix.MakeZRotation(yaw) @ R, [xy[0], xy[1], height])
    return X_WT @ X_TO


def set_objects(station: Station, context: Context, poses: dict[str, RigidTransform]) -> None:
    """Each object of ``poses`` there, the others parked, at rest."""
    station.place_objects(context, POSE_CLASS_OBJECTS, poses)


# ------------------------------------------------------------------------------------------- perception
def shipped_camera() -> CameraModel:
    """The workspace camera as calibrated (``drake-grasp calibrate lwa4d_table --camera workspace``), shipped."""
    return CameraModel.from_yaml(MODELS / "camera.yaml")


def measured_table(camera_file: str | Path | None = None) -> RigidTransform:
    """X_WT of the table's top as the calibration of ``camera_file`` (default: the shipped one) measured it: its
    ``table.json``."""
    return support_of(camera_file or MODELS / "camera.yaml")


def free_area_roi(camera: CameraModel, X_WT: RigidTransform, margin: float = 0.06) -> np.ndarray:
    """HxW bool: the table's free area (and ``margin`` around it) as ``camera`` (calibrated) sees it."""
    return plane_region_mask(camera, X_WT, FREE_AREA, margin)


def yaw_reference(X_WT: RigidTransform) -> np.ndarray:
    """YAW_REFERENCE_T in W: where a class's yaw (relative to the line of sight) is the world yaw."""
    return X_WT @ np.array([*YAW_REFERENCE_T, 0.0])


def make_classifier(camera: CameraModel, X_WT: RigidTransform, dictionary: ColourDictionary,
                    checkpoint: str | Path) -> PoseClassifier:
    """The pose-class estimator for a calibrated ``camera`` over the table at X_WT."""
    from drake_grasp.learning.models.pose_predictor import load_model

    models = {name: ObjectModel(REST_HEIGHT[name], STANDING_HEIGHT.get(name)) for name in POSE_CLASS_OBJECTS}
    models["screwdriver"] = ObjectModel(REST_HEIGHT["screwdriver"], part_x=SCREWDRIVER_HANDLE_X, part_channel=0)
    models["pen"] = ObjectModel(REST_HEIGHT["pen"], segment_x=PEN_SEGMENT_X, part_x=PEN_BARREL_X, part_channel=2,
                                part_share=0.45, orient_by_part=True)
    return PoseClassifier(dictionary, load_model(checkpoint), camera, float(X_WT.translation()[2]),
                          yaw_reference(X_WT), models, free_area_roi(camera, X_WT))


# ------------------------------------------------------------------------------------------- grasping
@dataclass
class PoseClassTask:
    """A trial's task: the object to pick (by name, as the classes name them) and where to put it (W)."""

    object: str
    destination_W: np.ndarray


def grasp_points(detection: PoseClassDetection) -> list[np.ndarray]:
    """Where (W) the gripper may take the detected object, in order: GRASP_X along its class centre's yaw from
    its centre."""
    axis = np.array([np.cos(detection.yaw), np.sin(detection.yaw), 0.0])
    return [detection.p_WO + x * axis for x in GRASP_X.get(detection.object, (0.0,))]


def footprint(detection: PoseClassDetection, p_W: np.ndarray | None = None, turn: float = 0.0,
              spread: float = YAW_SPREAD) -> tuple[MultiLineString, float]:
    """A detected object's footprint on the table (W xy): where its axis may lie (lying: HALF_LENGTH each way
    along its class centre's yaw, fanned ``spread`` either way, the yaw a class leaves open; upright: a point)
    and its half-width, centred at ``p_W`` (default: where it was seen) and turned by ``turn`` (rad)."""
    centre = np.asarray(detection.p_WO if p_W is None else p_W, float)[:2]
    if detection.upright:
        return MultiLineString([[centre, centre]]), GRIP_WIDTH[detection.object] / 2
    axes = []
    for yaw in detection.yaw + turn + np.linspace(-spread, spread, FAN_STEPS):
        half = HALF_LENGTH[detection.object] * np.array([np.cos(yaw), np.sin(yaw)])
        axes.append([centre - half, centre + half])
    return MultiLineString(axes), GRIP_WIDTH[detection.object] / 2


def footprint_distance(a: tuple[MultiLineString, float], b: tuple[MultiLineString, float]) -> float:
    """The gap between two footprints (negative: they may overlap): their axes' distance less their half-widths."""
    (a_axes, ra), (b_axes, rb) = a, b
    axes = a_axes.distance(b_axes)  # a point's axis is a degenerate line
    return float(axes) - ra - rb if axes > 0.0 else -(ra + rb)


def measured_world(X_WT: RigidTransform) -> PerceivedWorld:
    """What the planners check besides the robot and the objects: the table's top as a box at its measured
    pose X_WT (the plant's table left out; its legs, under the top, are beyond the arm mounted on it)."""
    size = np.array(TABLE_TOP)
    top = ObstacleBox(X_WT @ np.array([0.0, 0.0, -size[2] / 2]), size)
    return PerceivedWorld([top], frozenset(("floor", ROBOT, *POSE_CLASS_OBJECTS)), info={"table": "measured"})


class PoseClassGraspTransform:
    """Pose-class's grasp-transform block: the task's object as perception classified it -> a top-down grasp
    across it at its class centre's yaw (either way round: the gripper is symmetric), at its segment's
    position, with the place pose over the destination. The planning scene holds the robot as measured, every
    classified object where perception puts it (the others parked away, unseen) and the table where the
    calibration measured it (X_WT, :func:`measured_world`)."""

    def __init__(self, planning: PlanningScene, X_WT: RigidTransform):
        self._planning = planning  # its belief: the robot as measured, the classified objects where perception puts them
        self._table_height = float(X_WT.translation()[2])
        self._X_WT = X_WT
        self._world = measured_world(X_WT)

    def targets(self, request: PlanRequest, task: PoseClassTask) -> GraspTargets | PlanFailure:
        if task is None:
            return PlanFailure("planning_failed", "no task: set one with TrialRun.set_task")
        seen: SceneDetection = request.detections[0]
        found = seen.of(task.object)
        if found is None:
            named = ", ".join(o.object for o in seen.objects) or "nothing"
            return PlanFailure("not_recognised", f"no segment classified as a {task.object} (seen: {named})")
        if found.upright:
            return PlanFailure("unreachable", f"the {task.object} stands upright: no top-down grasp across it")
        self._planning.believe_robot(ROBOT, request.q_robot)
        poses = {name: object_pose(self._X_WT, name, o.upright, o.yaw, (self._X_WT.inverse() @ o.p_WO)[:2])
                 for name in POSE_CLASS_OBJECTS if (o := seen.of(name)) is not None}
        set_objects(self._planning.station, self._planning.belief, poses)
        height = self._table_height + max(REST_HEIGHT[task.object], GRASP_HEIGHT_MIN)
        # The gripper takes the object at its grasp point and puts its centre on the destination, turned about
        # the vertical by whichever of PLACE_TURNS the arm reaches first (at any yaw it rests there as well).
        # Put down only where the object's footprint keeps clear of every other segment's, as perception sees
        # them, whatever yaw their classes leave open (an object lying by the free area's edge may reach over
        # the destination).
        # Where that leaves no turn, it is put down as near the destination as one does (PLACE_SHIFTS).
        others = [footprint(o) for o in seen.objects if o is not found]
        for shift in PLACE_SHIFTS:
            destination = task.destination_W + self._X_WT.rotation() @ np.array([*shift, 0.0])
            clear_turns = [turn for turn in np.radians(PLACE_TURNS_DEG)
                           if all(footprint_distance(footprint(found, destination, turn), other) >= PLACE_CLEARANCE
                                  for other in others)]
            if clear_turns:
                break
        else:
            return PlanFailure("unreachable", f"the destination is taken: no turn of the {task.object} within "
                                              f"{np.linalg.norm(PLACE_SHIFTS[-1]) * 100:.1f} cm of it keeps "
                                              f"{PLACE_CLEARANCE * 100:.0f} cm from the other objects seen")
        close_width = max(0.0, GRIP_WIDTH[task.object] - SQUEEZE.get(task.object, SQUEEZE_DEFAULT))
        alternatives = []
        for p_grasp, turn in itertools.product(grasp_points(found), (0.0, np.pi)):
            offset = np.append(p_grasp[:2] - found.p_WO[:2], 0.0)
            R = top_down(found.yaw + turn, closing="across")
            X_WG = RigidTransform(R, [p_grasp[0], p_grasp[1], height])
            places = []
            for place_turn in clear_turns:
                R_turn = RotationMatrix.MakeZRotation(place_turn)
                p = destination + R_turn @ offset
                places.append(RigidTransform(R_turn @ R, [p[0], p[1], height + PLACE_DROP]))
            alternatives.append({ARM: GraspTarget(ARM, X_WG, pregrasp_pose(X_WG, MOTION.pregrasp_distance),
                                                  task.object, X_WG_places=tuple(places), close_width=close_width)})
        return GraspTargets(self._planning.believed_positions(), [alternatives], preferred=ARM,
                            info={"pose_class": found.pose_class, "p_WO": found.p_WO,
                                  "place_shift_m": float(np.linalg.norm(shift))}, world=self._world)


# ------------------------------------------------------------------------------------------- the rig
@dataclass
class PoseClassRig:
    trial: TrialRig
    classifier: PoseClassifier
    X_WT_measured: RigidTransform  # the table's top as calibrated: what every decision uses

    @property
    def station(self) -> Station:
        return self.trial.station


@cache
def pose_class_rig(illumination: str | None, sensing: str = "realistic", meshcat: Meshcat | None = None,
                   camera_file: str | None = None, dictionary_file: str | None = None,
                   checkpoint: str | None = None, lights: str = "") -> PoseClassRig:
    """The trial rig under ``illumination`` with the shipped (or given) calibrated camera and its measured table,
    colour dictionary and MPCNN checkpoint."""
    from drake_grasp.learning.models.pose_predictor import SHIPPED

    station = pose_class_station(illumination, sensing, meshcat, lights)
    X_WT = measured_table(camera_file)
    camera = CameraModel.from_yaml(camera_file) if camera_file else shipped_camera()
    dictionary = ColourDictionary.load(dictionary_file or SHIPPED_DICTIONARY)
    classifier = make_classifier(camera, X_WT, dictionary, checkpoint or SHIPPED)
    planning = PlanningScene(station)
    rig = build_trial_rig(planning, robot=ROBOT, camera=CAMERA, estimators=[classifier],
                          transform=PoseClassGraspTransform(planning, X_WT), targets=POSE_CLASS_OBJECTS,
                          motion=MOTION, annotators=[annotate], look_timeout=1.0, calibration=camera)
    return PoseClassRig(rig, classifier, X_WT)


# ------------------------------------------------------------------------------------------- one trial
@dataclass(frozen=True)
class PoseTrialSpec:
    """One row of the experiment design: the object to pick, alone or with the other two, its nominal yaw (deg,
    from the camera's line of sight; the trial adds up to a step more) and the light."""

    trial: int
    object: str
    scene: str  # "single" | "three"
    yaw_deg: float
    illumination: str
    lights: str = ""  # a user's test light (its LightParameters' YAML text); "": the shipped one of that name

    @property
    def scenario(self) -> str:
        return SCENARIO


@dataclass
class PoseTrialResult(TrialFigures):
    spec: PoseTrialSpec
    seed: int
    outcome: str
    sensing: str = "realistic"
    reason: str = ""
    true_class: int | None = None
    predicted_class: int | None = None
    recognition: str = "not_found"  # "correct" | "wrong_class" | "not_found"
    yaw_deg: float | None = None  # the target's true yaw from the line of sight
    place_error_mm: float | None = None  # the object's final distance from the destination
    estimate_error_mm: float | None = None  # the perceived position vs the truth (the target's)
    estimate_error_deg: float | None = None  # the class centre's yaw vs the truth (modulo the object's period)
    table_height_error_mm: float | None = None  # the measured table's height vs the truth

    def record(self) -> dict[str, Any]:
        r = _round
        return {"trial": self.spec.trial, "seed": self.seed, "object": self.spec.object, "grasp": "top",
                "scenario": self.spec.scenario, "scene": self.spec.scene, "illumination": self.spec.illumination,
                "arm": ARM if self.planning_s is not None and self.outcome not in ("not_recognised",) else None,
                "sensing": self.sensing, "outcome": self.outcome, "reason": self.reason,
                "recognition": self.recognition, "true_class": self.true_class,
                "predicted_class": self.predicted_class, "yaw_deg": r(self.yaw_deg),
                "place_error_mm": r(self.place_error_mm), "estimate_error_mm": r(self.estimate_error_mm),
                "estimate_error_deg": r(self.estimate_error_deg),
                "table_height_error_mm": r(self.table_height_error_mm), "perception_s": r(self.perception_s),
                "planning_s": r(self.planning_s), **timing_record(self)}


def _round(value: float | None, digits: int = 4) -> float | None:
    return None if value is None else round(float(value), digits)


def sample_scene(rng: np.random.Generator, spec: PoseTrialSpec, p_WC: np.ndarray, X_WT: RigidTransform
                 ) -> dict[str, tuple[float, np.ndarray]]:
    """Where the objects lie (table xy) and their world yaws (rad): the target at the spec's yaw from the line
    of sight (plus up to 10 deg), the others (three-object scenes: the rest of Table II's objects) at any yaw;
    footprints SEPARATION apart."""
    names = [spec.object] + ([o for o in TABLE_II_OBJECTS if o != spec.object] if spec.scene == "three" else [])
    for _ in range(1000):
        spots = [np.array([rng.uniform(*FREE_AREA[0]), rng.uniform(*FREE_AREA[1])]) for _ in names]
        if all(np.linalg.norm(spots[i] - spots[j]) >= HALF_LENGTH[names[i]] + HALF_LENGTH[names[j]] + SEPARATION
               for i in range(len(names)) for j in range(i)):
            break
    else:
        raise RuntimeError(f"no room on the free area for {', '.join(names)}")
    scene = {}
    for k, (name, xy) in enumerate(zip(names, spots)):
        relative = spec.yaw_deg + rng.uniform(0.0, 10.0) if k == 0 else rng.uniform(0.0, 360.0)
        scene[name] = (np.radians(relative + line_of_sight_turn(p_WC, X_WT, xy)), xy)
    return scene


def line_of_sight_turn(p_WC: np.ndarray, X_WT: RigidTransform, xy: np.ndarray) -> float:
    """How far (deg) the camera's line of sight to table point ``xy`` turns from its line to the free area's
    centre: a yaw from the line of sight plus this is the world yaw."""
    return bearing_deg(p_WC, X_WT @ np.array([xy[0], xy[1], 0.0])) - bearing_deg(p_WC, yaw_reference(X_WT))


def run_trial(spec: PoseTrialSpec, seed: int, *, keep_frames: bool = False, meshcat: Meshcat | None = None,
              sensing: str = "realistic") -> PoseTrialResult:
    """Run one trial of the design (see the module's docstring)."""
    start = time.perf_counter()
    rig = pose_class_rig(spec.illumination, sensing, meshcat, lights=spec.lights)
    station = rig.station
    rng = np.random.default_rng([seed, spec.trial])
    trial = TrialRun(rig.trial, (seed, spec.trial))
    # The truth, for presentation and scoring: the camera's and the table's poses in the plant.
    p_WC = station.camera_model(CAMERA, trial.context).X_WC.translation()
    X_WT = table_top(station, trial.context)
    scene = sample_scene(rng, spec, p_WC, X_WT)
    truth = {name: object_pose(X_WT, name, False, yaw, xy) for name, (yaw, xy) in scene.items()}
    set_objects(station, trial.context, truth)
    destination = X_WT @ np.array([*DESTINATION_T, 0.0])
    # The task as the robot is given it: the destination's spot on the table as it measured the table.
    trial.set_task(PoseClassTask(spec.object, rig.X_WT_measured @ np.array([*DESTINATION_T, 0.0])))
    trial.set_targets([spec.object])
    outcome = trial.run(station.robots[ROBOT].home, [], keep_frames, max_time=MAX_TIME)
    status = outcome.status
    yaw, xy = scene[spec.object]
    relative = np.degrees(yaw) - line_of_sight_turn(p_WC, X_WT, xy)
    result = PoseTrialResult(spec, seed, "planning_failed", sensing, true_class=pose_class(spec.object, relative).index,
                             yaw_deg=float(relative % 360.0), table_height_error_mm=1000.0 * float(
                                 rig.X_WT_measured.translation()[2] - X_WT.translation()[2]))
    seen = status.estimates[0] if status.estimates else None
    if seen is not None and seen.valid:
        result.perception_s = seen.details.get("latency_s")
        found = seen.of(spec.object)
        if found is not None:
            result.predicted_class = found.pose_class
            result.recognition = "correct" if found.pose_class == result.true_class else "wrong_class"
            p_true = truth[spec.object].translation()
            result.estimate_error_mm = float(np.linalg.norm(found.p_WO[:2] - p_true[:2]) * 1000.0)
            result.estimate_error_deg = yaw_error_deg(spec.object, np.degrees(found.yaw), np.degrees(yaw))
    result.planning_s = status.planning_wall_s

    def score() -> dict[str, Any]:
        return dict(zip(("outcome", "reason", "place_error_mm"),
                        score_place(station, trial.context, spec.object, destination, outcome.contact)))

    return conclude(result, outcome, score, started=start, keep_frames=keep_frames)


def score_place(station: Station, context: Context, name: str, destination_W: np.ndarray, contact
                ) -> tuple[str, str, float]:
    """Outcome, reason and the distance (mm) of the object from the destination after the place: a
    ``collision`` if a robot link touched anything but the object at its fingers; ``success`` when the object
    rests on the table (its centre within 1 cm of its lying height) within PLACE_TOLERANCE of the destination."""
    plant = station.plant
    body = plant.GetBodyByName("body", plant.GetModelInstanceByName(name))
    p_WO = body.EvalPoseInWorld(station.plant_context(context)).translation()
    distance = float(np.linalg.norm(p_WO[:2] - destination_W[:2]))
    if contact is not None:
        return "collision", str(contact), distance * 1000.0
    resting = abs(p_WO[2] - destination_W[2] - REST_HEIGHT[name]) <= 0.01
    if not resting:
        return "dropped", f"the {name} ended {100 * (p_WO[2] - destination_W[2]):.1f} cm above the table", \
            distance * 1000.0
    if distance > PLACE_TOLERANCE:
        return "misplaced", f"{distance * 100:.1f} cm from the destination", distance * 1000.0
    return "success", "", distance * 1000.0
