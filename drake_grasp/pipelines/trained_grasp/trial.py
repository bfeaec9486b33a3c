"""The trained-grasp pipeline end to end; one trial is a pure function of (trial spec, seed).

A holder (tripod or human hand) presents an object at a random pose in front of one side of the PR2; the
head camera sees it; the object's pose comes from vision alone (colour markers or homography); the taught
grasp X_OG gives the wrist target X_WG = X_WO X_OG (eq. 4); IK chooses an arm (falling back to the other),
trajectory optimisation plans a collision-free path to the pre-grasp, the gripper approaches in a straight
line and closes, the holder lets go, and the arm lifts (the shared grasp execution of
:mod:`drake_grasp.trials.rig`). The simulator's ground truth only places the object and scores the
trial. The PR2's base is welded at the world origin, so the paper's base frame B is the world frame W here.

What is this pipeline's own: the presentation (:func:`sample_object_pose`), the planning scene
(:func:`planning_scene`), the grasp candidates (:class:`TaughtGraspTransform`) and the scoring rules
(:func:`score_hold`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from functools import cache, partial
from typing import Any, Literal

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis, Quaternion
from pydrake.common.schema import Rotation, Transform
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import AddModel, ModelDirective
from pydrake.systems.framework import Context

from drake_grasp.catalogue import ARMS, OBJECTS, Symmetry
from drake_grasp.errors import UserError
from drake_grasp.grasping.targets import GraspTarget, GraspTargets, PlanFailure, PlanRequest
from drake_grasp.grasping.taught import TaughtGrasp
from drake_grasp.grasping.transforms import grasp_pose, pregrasp_pose
from drake_grasp.paths import models_root
from drake_grasp.perception.calibration import encoder_calibration_of
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.camera_pose import ReferencePlane
from drake_grasp.perception.methods import PoseMethod, make_method
from drake_grasp.perception.obstacles import ObstacleBox, OccupancyOptions, PerceivedWorld, obstacle_boxes
from drake_grasp.perception.recognition import Recogniser
from drake_grasp.pipelines.trained_grasp.demonstrations import DEMONSTRATIONS, HOLD_POINTS
from drake_grasp.planning.grasp_motion import GraspMotionOptions
from drake_grasp.planning.planner import Mode
from drake_grasp.planning.scene import PlanningScene
from drake_grasp.planning.world import leave_out_of_renders, unknown_models
from drake_grasp.poses import pose_error
from drake_grasp.scenarios.scenario import load_scenario
from drake_grasp.scenarios.station import Station, build_station, parking
from drake_grasp.trials.rig import TrialRig, build_trial_rig
from drake_grasp.trials.runner import TrialFigures, TrialOutcome, TrialRun, conclude, timing_record

ROBOT = "pr2"
CAMERA = "head"
MOTION = GraspMotionOptions(pregrasp_distance=0.10, retreat=0.15, lift_height=0.10, release_hold=True)
PREGRASP_DISTANCE = MOTION.pregrasp_distance
LIFT_HEIGHT = MOTION.lift_height
SUCCESS_TOLERANCE = (0.01, np.radians(10.0))  # achieved vs taught object-to-wrist pose
# Rolls about the tool axis rendered against the depth image: the wrench's quarter turns (face or side seen,
# which way up), the screwdriver's every 30 deg (vision leaves it open).
ROLL_HYPOTHESES: dict[Symmetry, int] = {"none": 1, "x_half_turn": 4, "x_axis": 12}
SCENE_WINDOW_M = 0.12  # m about the estimated object, in the depth comparison
KNOWN_MODELS = (ROBOT, "floor")  # what the robot models of its world: itself and the floor it stands on
# The planning scene's obstacles: 2 cm voxels of the head camera's points in front of the robot, above the floor;
# what the camera did not see beneath an obstacle is solid.
WORKSPACE = OccupancyOptions(lower=(0.1, -1.0, 0.05), upper=(1.3, 1.0, 1.9), unseen_below=True)
ROBOT_MARGIN = 0.04  # m: points this near the robot's own links (at its measured posture) are its own
TARGET_MARGIN = 0.025  # m: points this near a held object's estimate are the object's (with perception's error)
EXPLAINED = 0.03  # m: a depth this near the belief's rendering of the robot and objects is theirs
SCENE_DEPTH_CLIP = 0.05  # m: a pixel's depth difference counts at most this much
LOOK_TIMEOUT = 1.0  # s of simulated time a look may take to find every object
# rad (pan, tilt) from the home posture of the search looks: the right and left of the workspace, then lower.
SEARCH_LOOKS = ((-0.45, 0.0), (0.45, 0.0), (-0.45, 0.25), (0.45, 0.25), (0.0, 0.25))
HOLDER_NEAR = 0.15  # m: obstacle boxes with their centre this near a held object's estimate are its holder's
WITHDRAW = 0.06  # m the gripper takes the object away from its holder before the lift (see withdrawal)
HOLDER_SIDE = 0.01  # m: how far towards the gripper the holder's gripping link may sit
LATERAL = (0.10, 0.35)  # m: how far to the side of the robot's centre a single object is presented
PRESENTATIONS = ("paper", "wide")  # the experimenters' presentations, or the whole workspace at any tilt
WIDE_REGION = ((0.35, 0.85), (-0.60, 0.60), (0.70, 1.30))  # m: x, y, z of a wide presentation's object origin
TRIPOD_CLEARANCE = 0.50  # m: a tripod's ball head stands at least this far in front (its legs clear the base)
SCENARIOS = {"tripod": "pr2_tripod", "hand": "pr2_hand", "tripod+hand": "pr2_dual"}  # by holder(s)
# The head camera as the PR2 calibrated it (``drake-grasp calibrate pr2_tripod --camera head --seed 0``: hand-eye,
# the board in its right gripper): intrinsics and its mount on the head; the trials' perception uses it.
HEAD_CAMERA = models_root() / "trained_grasp" / "camera.yaml"
FLOOR = ReferencePlane(height=0.0)  # the PR2 stands on it (z = 0): its head camera's tilt and height follow


@dataclass(frozen=True)
class TrialSpec:
    """One row of the experiment design: what is presented, by whom, in front of which arm."""

    trial: int
    object: str
    grasp: str  # "top" | "side"
    holder: str  # "tripod" | "hand" ("tripod+hand": a dual-arm trial, see dual_arm.py)
    side: str  # "right" | "left" ("both"; "any": a wide presentation, the side drawn with the pose)
    presentation: str = "paper"  # see PRESENTATIONS

    @property
    def setting(self) -> str:
        """The paper's name for the trial's setting: general (a tripod), human (a hand), dual-arm (both)."""
        return {"tripod": "general", "hand": "human"}.get(self.holder, "dual-arm")

    @property
    def scenario(self) -> str:
        """The shipped scenario the trial runs in."""
        return SCENARIOS[self.holder]


@dataclass
class TrialResult(TrialFigures):
    spec: TrialSpec
    seed: int
    outcome: str
    sensing: str = "realistic"
    arm: str | None = None
    reason: str = ""
    grasp_done_after_pose_s: float | None = None  # simulated time from the pose estimate to the end of the lift
    translation_error_mm: float | None = None  # achieved vs taught X_OG
    rotation_error_deg: float | None = None
    estimate_error_mm: float | None = None  # the vision error itself (estimate vs truth; worst object)
    estimate_error_deg: float | None = None  # (modulo the object's symmetry)
    looks: int | None = None  # search looks after the home posture before every object was seen
    planning_scene_s: float | None = None  # wall time to build the planning scene's obstacles from depth
    obstacles: int | None = None  # boxes in it
    recognised: str | None = None  # the object perception named (None: it saw none)
    X_WO: RigidTransform | None = None  # the presented pose (ground truth), recorded for wide presentations
    approach_W: np.ndarray | None = None  # the taught grasp's approach axis there (see presented_approach)

    def record(self) -> dict[str, Any]:
        side = self.spec.side
        if side == "any" and self.X_WO is not None:
            side = side_of(self.X_WO.translation())
        presented = {} if self.X_WO is None else {
            "p_WO": _rounded(self.X_WO.translation()), "x_axis_W": _rounded(self.X_WO.rotation().matrix()[:, 0]),
            "approach_W": _rounded(self.approach_W)}
        return {"trial": self.spec.trial, "seed": self.seed, "object": self.spec.object, "grasp": self.spec.grasp,
                "scenario": self.spec.scenario, "setting": self.spec.setting, "holder": self.spec.holder,
                "sensing": self.sensing, "presentation": self.spec.presentation, **presented,
                "side": side, "arm": self.arm, "recognised": self.recognised, "outcome": self.outcome,
                "reason": self.reason,
                "perception_s": _round(self.perception_s), "planning_s": _round(self.planning_s),
                "grasp_done_after_pose_s": _round(self.grasp_done_after_pose_s),
                "translation_error_mm": _round(self.translation_error_mm),
                "rotation_error_deg": _round(self.rotation_error_deg),
                "estimate_error_mm": _round(self.estimate_error_mm),
                "estimate_error_deg": _round(self.estimate_error_deg), "looks": self.looks,
                "planning_scene": "depth", "planning_scene_s": _round(self.planning_scene_s), "camera": "calibrated",
                "obstacles": self.obstacles, **timing_record(self)}


def side_of(p_W: np.ndarray) -> str:
    """The side of the robot a point is on: "right" (y < 0) or "left"."""
    return "right" if p_W[1] < 0 else "left"


def _round(value: float | None, digits: int = 4) -> float | None:
    return None if value is None else round(float(value), digits)


def _rounded(vector: np.ndarray | None, digits: int = 4) -> list[float] | None:
    return None if vector is None else [round(float(v), digits) for v in vector]


def symmetric_variants(X_OG: RigidTransform, symmetry: Symmetry, steps: int = 8) -> list[RigidTransform]:
    """The grasps equivalent to X_OG under the object's symmetry (the same grasp of the same object); a
    continuous symmetry about x is sampled every 360/``steps`` deg."""
    turns = {"x_half_turn": [0.0, np.pi], "x_axis": list(np.linspace(0, 2 * np.pi, steps, endpoint=False))}
    return [RigidTransform(RotationMatrix.MakeXRotation(a)) @ X_OG for a in turns.get(symmetry, [0.0])]



# ------------------------------------------------------------------------------------------- the objects
@dataclass(frozen=True, eq=False)
class HeldObject:
    """What this pipeline needs of an object a holder presents: its ``name`` (its model instance), its model
    ``file`` (a package:// or file:// URL), the pose method that sees it (``method`` makes it; ``method_name``
    names it in taught grasps), where each holder grips it (``X_OH`` by holder), how it is presented (a "book"
    shows the head camera its cover; a "tool" is held at any heading) and the grasps a teacher demonstrates on
    it (X_OG by grasp name)."""

    name: str
    file: str
    method_name: str
    method: Callable[[], PoseMethod]
    X_OH: Mapping[str, RigidTransform]
    kind: Literal["tool", "book"]
    demonstrations: Mapping[str, RigidTransform]


_USER_OBJECTS: dict[str, HeldObject] = {}


def register_object(obj: HeldObject) -> None:
    """Make a user's object known to this pipeline by its name: its rig, teaching (``teach``) and trials
    (:func:`run_trial`) then take it as they take a shipped one."""
    if obj.name in OBJECTS:
        raise UserError(f"'{obj.name}' is a shipped object's name: give your object another")
    _USER_OBJECTS[obj.name] = obj
    held_objects_rig.cache_clear()  # a rig built for an object of the same name before is stale


def held_object(name: str) -> HeldObject:
    """The object ``name``: a user's registered one, else the catalogue's (UserError for neither)."""
    if name in _USER_OBJECTS:
        return _USER_OBJECTS[name]
    spec = OBJECTS.get(name)
    if spec is None or spec.method is None:
        known = [o for o in OBJECTS if OBJECTS[o].method] + list(_USER_OBJECTS)
        raise UserError(f"unknown object '{name}' (known: {', '.join(known)})")
    return HeldObject(name, f"package://drake_grasp/objects/{name}.sdf", spec.method,
                      partial(make_method, spec.method, name),
                      {holder: points[name] for holder, points in HOLD_POINTS.items() if name in points},
                      object_kind(name), {grasp: X for (o, grasp), X in DEMONSTRATIONS.items() if o == name})


def object_kind(name: str) -> Literal["tool", "book"]:
    """How object ``name`` is presented (see :class:`HeldObject`), without making its pose method."""
    if name in _USER_OBJECTS:
        return _USER_OBJECTS[name].kind
    return "book" if "book" in OBJECTS[name].tags else "tool"


# ------------------------------------------------------------------------------------------- the rig
@dataclass
class HeldObjectsRig:
    """The shared trial rig with what this pipeline adds: the held objects, their pose methods and holders."""

    trial: TrialRig
    methods: list[PoseMethod]  # per hold: the presented objects' (for presenting, teaching and scoring)
    instances: list[str]  # the held objects' model instance names, per hold
    holders: list[str]
    recogniser: Recogniser | None = None  # a single hold's perception: every known object's method

    @property
    def station(self) -> Station:
        return self.trial.station

    @property
    def method(self) -> PoseMethod:
        return self.methods[0]


def trial_rig(holder: str, object_name: str, meshcat: Meshcat | None = None, sensing: str = "realistic", *,
              lift_height: float = LIFT_HEIGHT) -> HeldObjectsRig:
    """The rig of one object held by ``holder`` ("tripod" or "hand") in front of the PR2, lifting it by
    ``lift_height`` (m) after the grasp; the robot recognises it among the known objects (:func:`known_objects`,
    the others parked in its station: its planning scene can put any of them where it saw one)."""
    return held_objects_rig((holder,), (object_name,), SCENARIOS[holder], meshcat, sensing, lift_height=lift_height)


@cache
def held_objects_rig(holders: tuple[str, ...], objects: tuple[str, ...], scenario_name: str,
                     meshcat: Meshcat | None = None, sensing: str = "realistic", *,
                     lift_height: float = LIFT_HEIGHT) -> HeldObjectsRig:
    """A rig from a shipped scenario whose holds (in order) are by ``holders``: hold i takes ``objects[i]``
    (at its hold point) in place of the scenario's object, and the planner plans with every estimate. One hold:
    its perception recognises the object among the known ones. Two (dual-arm): each hold's object has its own
    method, which finds it by its own markers (the pair is told, which is where is seen)."""
    scenario = load_scenario(scenario_name)
    scenario.sensing = sensing
    # The robot's driver takes off the encoder offsets its own calibration measured (beside its camera's).
    scenario.robots[ROBOT].encoder_calibration = encoder_calibration_of(HEAD_CAMERA)
    scenario.cameras[CAMERA].label = False  # perception and scoring never read labels; rendering them costs
    instances = []
    held = [held_object(name) for name in objects]
    for hold, holder, obj in zip(scenario.holds, holders, held, strict=True):
        placeholder = hold.object_frame.split("::")[0]
        instance = obj.name if len(objects) == 1 else f"{placeholder}_{obj.name}"
        for directive in scenario.directives:
            if directive.add_model is not None and directive.add_model.name == placeholder:
                directive.add_model.name = instance
                directive.add_model.file = obj.file
        if holder not in obj.X_OH:
            raise UserError(f"{obj.name}: no hold point for a {holder} (it has: {', '.join(obj.X_OH) or 'none'})")
        X_HO = obj.X_OH[holder].inverse()
        hold.object_frame = f"{instance}::body"
        hold.X_HO = Transform(translation=X_HO.translation(), rotation=Rotation(X_HO.rotation()))
        instances.append(instance)
    recognising = len(objects) == 1
    others = [name for name in known_objects() if recognising and name not in objects]
    for name in others:
        scenario.directives.append(ModelDirective(add_model=AddModel(file=held_object(name).file, name=name)))
    station = build_station(scenario, meshcat=meshcat, source=f"{scenario_name} holding {', '.join(objects)}")
    for k, name in enumerate(others):  # the known objects not presented, parked out of view
        station.plant.SetDefaultFloatingBaseBodyPose(station.object_body(name), parking(k))
    methods = [obj.method() for obj in held]
    recogniser = None
    estimators, annotators = [m.estimator for m in methods], [m.annotate for m in methods]
    if recognising:
        recogniser = Recogniser([methods[0]] + [held_object(name).method() for name in others])
        estimators, annotators = [recogniser], [recogniser.annotate]
    planning = PlanningScene(station)
    rig = build_trial_rig(planning, robot=ROBOT, camera=CAMERA, estimators=estimators,
                          transform=TaughtGraspTransform(planning, known=tuple(instances + others)),
                          targets=instances,
                          motion=replace(MOTION, lift_height=lift_height), annotators=annotators,
                          look_timeout=LOOK_TIMEOUT, reference_plane=FLOOR,
                          calibration=CameraModel.from_yaml(HEAD_CAMERA))
    return HeldObjectsRig(rig, methods, instances, list(holders), recogniser)


def known_objects() -> list[str]:
    """The objects the robot has pose methods and taught grasps for: the catalogue's and a user's registered."""
    return [name for name, spec in OBJECTS.items() if spec.method is not None] + list(_USER_OBJECTS)


def present(rig: HeldObjectsRig, trial: TrialRun, index: int, rng: np.random.Generator, object_name: str,
            side: str, X_OG: RigidTransform, lateral: tuple[float, float] = LATERAL, *,
            presentation: str = "paper") -> RigidTransform:
    """Draw a pose for held object ``index`` (see :func:`sample_object_pose`, or :func:`sample_wide_pose` for a
    "wide" ``presentation``), put its holder there and return the object's pose X_WO (ground truth, for
    scoring only)."""
    station = rig.station
    p_WC = station.camera_model(CAMERA, trial.context).X_WC.translation()
    hold = station.holds[index]
    X_OH = hold.X_HO.inverse()
    p_OB = (X_OH @ hold.holder.GetFixedPoseInBodyFrame().inverse()).translation()
    if presentation == "wide":
        X_WO = sample_wide_pose(rng, object_name, p_WC, X_OH, p_OB, rig.holders[index])
    else:
        X_WO = sample_object_pose(rng, object_name, side, X_OG, rig.methods[index].symmetry, p_WC, X_OH, p_OB,
                                  rig.holders[index], lateral)
    pose_holder(station, station.plant_context(trial.context), X_WO, index)
    return X_WO


def pose_holder(station: Station, plant_context: Context, X_WO: RigidTransform, index: int = 0) -> None:
    """Set holder ``index``'s joints in ``plant_context`` so that its grip frame holds object frame O at X_WO."""
    plant, hold = station.plant, station.holds[index]
    X_WH = X_WO @ hold.X_HO.inverse()
    model = hold.holder.model_instance()
    X_WBase = plant.GetFrameByName("base", model).CalcPoseInWorld(plant_context)
    for name in ("x", "y", "z"):
        plant.GetJointByName(name, model).set_translation(plant_context, 0.0)
    plant.GetJointByName("ball", model).set_angles(
        plant_context, RollPitchYaw(X_WBase.rotation().inverse() @ X_WH.rotation()).vector())
    offset = X_WBase.rotation().inverse() @ (X_WH.translation() - hold.holder.CalcPoseInWorld(plant_context).translation())
    for name, value in zip(("x", "y", "z"), offset):
        plant.GetJointByName(name, model).set_translation(plant_context, value)


def place_object(station: Station, context: Context, X_WO: RigidTransform) -> None:
    """Put the holder where it holds the object's frame O at X_WO, lock it and weld the object there."""
    pose_holder(station, station.plant_context(context), X_WO)
    station.initialize(context)


def sample_object_pose(rng: np.random.Generator, object_name: str, side: str, X_OG: RigidTransform,
                       symmetry: Symmetry, p_WC: np.ndarray, X_OH: RigidTransform, p_OB: np.ndarray,
                       holder: str, lateral: tuple[float, float] = LATERAL) -> RigidTransform:
    """A random pose in front of one side of the PR2 that a person would present for this grasp.

    Position uniform in x 0.50-0.65 m, |y| in ``lateral`` on the given side, z 0.85-1.05 m. Tools: the tool
    axis at any heading, pitched up to 25 deg, any roll. Books: held up facing the head camera at ``p_WC`` (cover
    normal within 35 deg of the direction to it), turned within 30 deg of having the grasped edge outwards. As the
    paper's experimenters did, poses are redrawn until the taught grasp (``X_OG``, or an equivalent under the
    object's symmetry) approaches from the robot's side: its approach axis points away from the robot
    (x component >= 0.3) and not upwards from below (z component <= 0.3), from the side the holder leaves
    free: the holder's gripping link (its origin ``p_OB`` in O) is not between the gripper and the object.
    The holder grips at ``X_OH``. A "tripod"'s ball head tilts at most 60 deg (its +z, from the ball to the
    object, at least half up); a "hand"'s person stands in front of the robot: the forearm (the hand's -x)
    points away from it (x component >= 0.3).
    """
    for _ in range(1000):
        X_WO = _random_object_pose(rng, object_name, side, p_WC, lateral)
        R_WH = (X_WO.rotation() @ X_OH.rotation()).matrix()
        if (holder == "hand" and -R_WH[0, 0] < 0.3) or (holder == "tripod" and R_WH[2, 2] < 0.5):
            continue
        p_WB = X_WO @ p_OB
        for X in symmetric_variants(X_OG, symmetry):
            X_WG = X_WO @ X
            approach = X_WG.rotation().matrix()[:, 0].copy()
            if approach[0] >= 0.3 and approach[2] <= 0.3 and (p_WB - X_WG.translation()) @ approach >= -HOLDER_SIDE:
                return X_WO
    raise RuntimeError(f"no pose of {object_name} lets its taught grasp approach from the robot")


def sample_wide_pose(rng: np.random.Generator, object_name: str, p_WC: np.ndarray, X_OH: RigidTransform,
                     p_OB: np.ndarray, holder: str) -> RigidTransform:
    """A random pose anywhere in the workspace in front of the PR2, at any tilt (beyond the paper).

    Position uniform in WIDE_REGION (both sides, near and far, low and high, some of it out of either arm's
    reach); rotation uniform over SO(3). Nothing about the grasp is asked: the taught grasp may point at the
    robot, come from below or be blocked by the holder, which the trial then counts. What is asked is what a
    holder can do and a camera needs: a book shows its cover to the head camera at ``p_WC`` (its normal
    within 90 deg of the direction to it); a "tripod"'s ball head tilts at most 90 deg and stands
    TRIPOD_CLEARANCE in front of the robot (its legs clear the base; the holder grips at ``X_OH``, its
    gripping link at ``p_OB`` in O); a "hand"'s forearm does not point at the robot.
    """
    lower, upper = np.array(WIDE_REGION).T
    for _ in range(10000):
        p_WO = rng.uniform(lower, upper)
        quaternion = rng.normal(size=4)
        R_WO = RotationMatrix(Quaternion(quaternion / np.linalg.norm(quaternion)))
        if object_kind(object_name) == "book" and R_WO.matrix()[:, 2] @ (p_WC - p_WO) <= 0.0:
            continue
        X_WO = RigidTransform(R_WO, p_WO)
        R_WH = (R_WO @ X_OH.rotation()).matrix()
        if holder == "hand" and -R_WH[0, 0] < 0.0:
            continue
        if holder == "tripod" and (R_WH[2, 2] < 0.0 or (X_WO @ p_OB)[0] < TRIPOD_CLEARANCE):
            continue
        return X_WO
    raise RuntimeError(f"no wide presentation of {object_name} that a {holder} can hold")


def presented_approach(X_WO: RigidTransform, X_OG: RigidTransform, symmetry: Symmetry) -> np.ndarray:
    """The approach axis (+x of G) in W of the taught grasp ``X_OG``'s equivalent (under ``symmetry``) that
    best approaches from the robot at the object pose ``X_WO`` (as :func:`_approach_score`)."""
    X_WG = max((X_WO @ X for X in symmetric_variants(X_OG, symmetry)), key=_approach_score)
    return X_WG.rotation().matrix()[:, 0].copy()


def _random_object_pose(rng: np.random.Generator, object_name: str, side: str, p_WC: np.ndarray,
                        lateral: tuple[float, float]) -> RigidTransform:
    sign = -1.0 if side == "right" else 1.0
    p_WO = np.array([rng.uniform(0.50, 0.65), sign * rng.uniform(*lateral), rng.uniform(0.85, 1.05)])
    if object_kind(object_name) == "book":
        # Cover (+z_O) towards the camera, +x_O (the grasped edge) towards the robot's outer side.
        z = (p_WC - p_WO) / np.linalg.norm(p_WC - p_WO)
        x = np.array([0.0, sign, 0.0]) - sign * z[1] * z
        x /= np.linalg.norm(x)
        R_face = RotationMatrix(np.column_stack([x, np.cross(z, x), z]))
        axis = rng.uniform(0, 2 * np.pi)
        tilt = RotationMatrix(AngleAxis(rng.uniform(0, np.radians(35)), [np.cos(axis), np.sin(axis), 0.0]))
        turn = RotationMatrix.MakeZRotation(rng.uniform(-np.radians(30), np.radians(30)))
        R_WO = R_face @ tilt @ turn
    else:
        R_WO = RotationMatrix(RollPitchYaw(rng.uniform(0, 2 * np.pi), rng.uniform(-np.radians(25), np.radians(25)),
                                           rng.uniform(0, 2 * np.pi)))
    return RigidTransform(R_WO, p_WO)


def look_at(station: Station, context: Context, side: str) -> np.ndarray:
    """Point the head at the centre of the side's workspace ("right", "left", or "both": straight ahead), as
    a teacher does (``teach``); returns the robot's posture command."""
    q = head_posture(station, side)
    pan = q[station.robots[ROBOT].posture_joints.index("head_pan_joint")]
    station.plant.GetJointByName("head_pan_joint").set_angle(station.plant_context(context), pan)
    return q


def head_posture(station: Station, side: str, pan_offset: float = 0.0, tilt_offset: float = 0.0) -> np.ndarray:
    """The home posture with the head towards ``side`` (see :func:`look_at`), turned by the offsets (rad)."""
    layout = station.robots[ROBOT]
    q = layout.home.copy()
    q[layout.posture_joints.index("head_pan_joint")] = np.arctan2(
        {"right": -0.22, "left": 0.22, "both": 0.0}[side], 0.58) + pan_offset
    q[layout.posture_joints.index("head_tilt_joint")] += tilt_offset
    return q


def search_looks(station: Station) -> list[np.ndarray]:
    """Where the head looks, after its home posture, while an object is not found: SEARCH_LOOKS in turn, a
    sweep of the workspace in front of the robot."""
    layout = station.robots[ROBOT]
    looks = []
    for pan, tilt in SEARCH_LOOKS:
        q = layout.home.copy()
        q[layout.posture_joints.index("head_pan_joint")] += pan
        q[layout.posture_joints.index("head_tilt_joint")] += tilt
        looks.append(q)
    return looks



# ------------------------------------------------------------------------------------------- planning
def _approach_score(X_WG: RigidTransform) -> float:
    """How well a gripper pose approaches from the robot: its approach axis forward, not up from below."""
    approach = X_WG.rotation().matrix()[:, 0]
    return float(approach[0] - max(0.0, approach[2]))


def planning_scene(station: Station, context: Context, request: PlanRequest, seen: list[TaughtObject],
                   known: tuple[str, ...] = ()) -> tuple[list[RigidTransform], PerceivedWorld]:
    """The planning scene in station context ``context`` (:func:`leave_unknown_out_of_renders` applied), the held objects'
    poses X_WO in it and the world the planners check: the robot as it stands (its joint measurements), each
    object seen (``seen[i]``, as recognised: its model instance and symmetry) where vision puts it, the other
    ``known`` objects out of view (the robot did not see them), and everything else as obstacles from
    the depth of every frame the head camera took (:func:`perceived_world`). Nothing of the holders is
    known: not their shape, their grip or where they stand.

    A tool's roll about its axis is what vision knows least (the wrench's face from its depth points; the
    screwdriver's not at all). So the rolls of ROLL_HYPOTHESES are rendered, the object alone, and the one
    whose depth best matches the camera's held depth image where the object would be is taken."""
    plant, scene = station.plant, station.plant_context(context)
    plant.SetPositions(scene, station.robots[ROBOT].model, request.q_robot)
    unseen = tuple(name for name in known if name not in {o.instance for o in seen})
    station.place_objects(context, unseen, {})
    poses = []
    for estimate, obj in zip(request.detections, seen):
        steps = ROLL_HYPOTHESES[obj.symmetry]
        candidates = [estimate.X_WO @ RigidTransform(RotationMatrix.MakeXRotation(2 * np.pi * k / steps))
                      for k in range(steps)]
        X_WO = candidates[0]
        if steps > 1 and request.depth is not None:
            X_WO = candidates[_best_roll(station, context, obj.instance, candidates, request)]
        _place(station, context, obj.instance, X_WO)
        poses.append(X_WO)
    return poses, perceived_world(station, context, request, [o.instance for o in seen])


def leave_unknown_out_of_renders(station: Station, context: Context, objects: tuple[str, ...]) -> None:
    """Leave every model the robot does not know (not KNOWN_MODELS, not one of the ``objects`` it knows, by model
    instance) out of the renders of station context ``context`` (a planning scene's belief: the roll hypotheses
    show the object alone)."""
    leave_out_of_renders(station, context, unknown_models(station, frozenset((*KNOWN_MODELS, *objects))))


def perceived_world(station: Station, context: Context, request: PlanRequest, instances: list[str]
                    ) -> PerceivedWorld:
    """The obstacles every frame of the search (``request.views``) sees in the workspace, less what the belief
    in station context ``context`` explains (:func:`unexplained`: the robot at its measured posture and the
    held objects where vision put them, rendered through the believed camera, with their visual geometry),
    the robot's own points (within ROBOT_MARGIN of its links' collision geometry) and the held objects'
    (within TARGET_MARGIN of their estimates, which also takes perception's error), as boxes."""
    start = time.perf_counter()
    plant = station.plant
    query = station.scene_graph.get_query_output_port().Eval(
        station.diagram.GetSubsystemContext(station.scene_graph, context))

    def geometries(names: list[str]) -> set:
        return {g for name in names for b in plant.GetBodyIndices(plant.GetModelInstanceByName(name))
                for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))}

    robot, targets = geometries([ROBOT]), geometries(instances)
    reach = max(ROBOT_MARGIN, TARGET_MARGIN)

    def keep(p_W: np.ndarray) -> np.ndarray:
        kept = np.ones(len(p_W), bool)
        for k, p in enumerate(p_W):
            for near in query.ComputeSignedDistanceToPoint(p, reach):
                if (near.id_G in robot and near.distance < ROBOT_MARGIN) or (
                        near.id_G in targets and near.distance < TARGET_MARGIN):
                    kept[k] = False
                    break
        return kept

    views = [(unexplained(station, context, depth, camera), camera) for depth, camera in request.views]
    boxes = obstacle_boxes(views, WORKSPACE, keep)
    return PerceivedWorld(boxes, frozenset((*KNOWN_MODELS, *instances)), time.perf_counter() - start,
                          {"views": len(request.views)})


def unexplained(station: Station, context: Context, depth: np.ndarray, camera: CameraModel) -> np.ndarray:
    """``depth`` (NaN: no return) less the pixels within EXPLAINED of what station context ``context`` (a belief)
    renders through ``camera``: the robot's own arms (their visual meshes, larger than the collision geometry
    the margins measure from), the objects where it believes them, the floor."""
    expected = station.render_depth_as(CAMERA, context, camera)
    explained = np.isfinite(expected) & (expected > 0) & (np.abs(depth - expected) < EXPLAINED)
    return np.where(explained, np.nan, depth).astype(np.float32)


def _place(station: Station, context: Context, instance: str, X_WO: RigidTransform) -> None:
    """Object ``instance``'s frame O (its body's, or its hold's object frame) at X_WO in a station context."""
    body = station.object_body(instance)
    X_BO = next((h.object.GetFixedPoseInBodyFrame() for h in station.holds if h.object.body() == body),
                RigidTransform())
    station.plant.SetFreeBodyPose(station.plant_context(context), body, X_WO @ X_BO.inverse())


def _window(camera: CameraModel, p_WO: np.ndarray) -> tuple[slice, slice]:
    """The image rows and columns within SCENE_WINDOW_M of the point p_WO."""
    uv, z = camera.project(p_WO)
    radius = SCENE_WINDOW_M * camera.fx / max(float(z[0]), 0.1)
    lo = np.clip(np.floor(uv[0] - radius), 0, [camera.width - 1, camera.height - 1]).astype(int)
    hi = np.clip(np.ceil(uv[0] + radius), 0, [camera.width - 1, camera.height - 1]).astype(int)
    return slice(lo[1], hi[1] + 1), slice(lo[0], hi[0] + 1)


def _best_roll(station: Station, context: Context, instance: str, candidates: list[RigidTransform],
               request: PlanRequest) -> int:
    """Which of the poses ``candidates`` of object ``instance`` the camera's held depth image matches best,
    the object alone: over the pixels where some candidate puts the object, the mean depth difference, each
    pixel's clipped at SCENE_DEPTH_CLIP; a pixel seen nearer than every candidate puts the object (a holder's
    fingers in front of it) is left out. Each is rendered through the camera the robot believes in
    (``request.camera``: its calibrated intrinsics, its pose from the encoders), as it does everything else."""
    window = _window(request.camera, candidates[0].translation())
    _place(station, context, instance, RigidTransform([0.0, 0.0, -10.0]))  # out of view: the background
    background = station.render_depth_as(CAMERA, context, request.camera)[window]
    predicted = []
    for X_WO in candidates:
        _place(station, context, instance, X_WO)
        predicted.append(station.render_depth_as(CAMERA, context, request.camera)[window])
    predicted = np.nan_to_num(np.array(predicted), nan=np.inf, posinf=np.inf)
    background = np.nan_to_num(background, nan=np.inf, posinf=np.inf)
    seen = np.nan_to_num(request.depth[window], nan=np.inf)
    somewhere = np.any(predicted < background - 1e-3, axis=0) & np.isfinite(seen) & (seen > 0)
    somewhere &= ~np.all(seen < predicted - SCENE_DEPTH_CLIP, axis=0)
    if not somewhere.any():
        return 0
    difference = np.minimum(np.abs(np.where(np.isfinite(predicted), predicted, 10.0) - seen), SCENE_DEPTH_CLIP)
    return int(np.argmin(difference[:, somewhere].mean(axis=1)))


@dataclass(frozen=True)
class TaughtObject:
    """What the robot was taught about one object: its grasps (arm -> grasp; only those arms take it), its
    symmetry and its model instance in the station."""

    grasps: Mapping[str, TaughtGrasp]
    symmetry: Symmetry
    instance: str


@dataclass
class TaughtTask:
    """A trial's task for :class:`TaughtGraspTransform`: per estimate, the objects it may be by name (one: the
    object is told; several: the estimate's recognised ``details["object"]`` picks)."""

    objects: list[Mapping[str, TaughtObject]]

    @classmethod
    def told(cls, objects: list[TaughtObject]) -> TaughtTask:
        """A task whose estimates are ``objects`` in order (no recognition)."""
        return cls([{o.instance: o} for o in objects])

    def seen(self, request: PlanRequest) -> list[TaughtObject] | PlanFailure:
        """The taught object each estimate of ``request`` is."""
        seen = []
        for estimate, candidates in zip(request.detections, self.objects):
            name = estimate.details.get("object") if len(candidates) > 1 else next(iter(candidates))
            if name not in candidates:
                return PlanFailure("planning_failed", f"recognised '{name}', which has no taught grasp for the task")
            seen.append(candidates[name])
        return seen


class TaughtGraspTransform:
    """Trained-grasp's grasp-transform block: the planning scene from the request, then for each held object
    X_WG = X_WO X_OG (eq. 4) for each grasp equivalent to the taught one under the object's symmetry (the ones
    approaching from the robot's side first), with its pre-grasp ``MOTION.pregrasp_distance`` back along the
    approach; the arm on the side the object was seen is tried first. ``known``: the model instances of every
    object the station holds that the robot could recognise (the planning scene puts those it did not see out
    of view); none where the objects are told (a diagram of one's own: the held objects are the known ones)."""

    def __init__(self, planning: PlanningScene, known: tuple[str, ...] = ()):
        self._planning = planning  # its belief: the world as believed, rebuilt for each request
        self._known = known
        station = planning.station
        told = tuple(station.plant.GetModelInstanceName(h.object.model_instance()) for h in station.holds)
        leave_unknown_out_of_renders(station, planning.belief, known or told)

    def targets(self, request: PlanRequest, task: TaughtTask) -> GraspTargets | PlanFailure:
        if task is None:
            return PlanFailure("planning_failed", "no task: set one with TrialRun.set_task")
        seen = task.seen(request)
        if isinstance(seen, PlanFailure):
            return seen
        poses, world = planning_scene(self._planning.station, self._planning.belief, request, seen, self._known)
        objects = []
        for X_WO, obj in zip(poses, seen):
            withdraw_W = withdrawal(X_WO.translation(), world.boxes)
            variants = {arm: sorted(symmetric_variants(g.X_OG, obj.symmetry),
                                    key=lambda X: -_approach_score(X_WO @ X)) for arm, g in obj.grasps.items()}
            alternatives = []
            for k in range(max((len(v) for v in variants.values()), default=0)):
                alternative = {}
                for arm, v in variants.items():
                    if k < len(v):
                        X_WG = grasp_pose(X_WO, v[k])
                        alternative[arm] = GraspTarget(arm, X_WG, pregrasp_pose(X_WG, MOTION.pregrasp_distance),
                                                       obj.instance, withdraw_W=withdraw_W)
                alternatives.append(alternative)
            objects.append(alternatives)
        seen_on = side_of(poses[0].translation())
        return GraspTargets(self._planning.believed_positions(), objects, preferred=seen_on,
                            info={"X_WO": poses, "planning_scene_s": world.build_s, "obstacles": len(world.boxes)},
                            world=world)


def withdrawal(p_WO: np.ndarray, boxes: list[ObstacleBox], distance: float = WITHDRAW) -> np.ndarray | None:
    """How the gripper takes a held object (its estimate at ``p_WO``) out of its holder before lifting it: by
    ``distance`` away from what holds it, as the camera saw it (the obstacle ``boxes`` within HOLDER_NEAR,
    their volume-weighted centre; a holder above: down and out). None (a straight lift) when nothing holds it or
    the way away is up within 30 deg: the lift itself takes it out. The grasp motion tries the ways out nearest
    this one too (:func:`~drake_grasp.planning.grasp_motion.withdrawals`)."""
    near = [b for b in boxes if np.linalg.norm(b.p_WB - p_WO) < HOLDER_NEAR]
    if not near:
        return None
    volumes = np.array([np.prod(b.size) for b in near])
    away = p_WO - volumes @ np.array([b.p_WB for b in near]) / volumes.sum()
    if np.linalg.norm(away) < 1e-6 or away[2] >= np.cos(np.radians(30.0)) * np.linalg.norm(away):
        return None
    return distance * away / np.linalg.norm(away)


# ------------------------------------------------------------------------------------------- one trial
def run_trial(spec: TrialSpec, seed: int, grasps: dict[tuple[str, str, str], TaughtGrasp], *,
              keep_frames: bool = False, meshcat: Meshcat | None = None, sensing: str = "realistic") -> TrialResult:
    """Run one trial of the experiment design; ``grasps`` keyed by (object, grasp, arm). The robot is told the
    grasp (``spec.grasp``), not the object: it recognises which known object it sees (:func:`taught_objects`),
    and a wrong name is the trial's failure (``misrecognised``). With ``meshcat`` the trial is drawn there and
    recorded (publish the recording afterwards)."""
    start = time.perf_counter()
    rig = trial_rig(spec.holder, spec.object, meshcat, sensing)
    station = rig.station
    rng = np.random.default_rng([seed, spec.trial])
    taught = taught_objects(rig.recogniser, grasps, spec.grasp)
    if spec.object not in taught:
        return TrialResult(spec, seed, "no_taught_grasp", sensing, reason=f"no taught {spec.grasp} grasp for {spec.object}")
    arm_grasps = taught[spec.object].grasps
    trial = TrialRun(rig.trial, (seed, spec.trial))
    side_grasp = arm_grasps.get(spec.side) or next(iter(arm_grasps.values()))
    X_WO_true0 = present(rig, trial, 0, rng, spec.object, spec.side, side_grasp.X_OG, presentation=spec.presentation)
    trial.set_task(TaughtTask([taught]))
    outcome = trial.run(station.robots[ROBOT].home, search_looks(station), keep_frames)
    result = TrialResult(spec, seed, "planning_failed", sensing)
    if spec.presentation == "wide":
        result.X_WO = X_WO_true0
        result.approach_W = presented_approach(X_WO_true0, arm_grasps.get(side_of(X_WO_true0.translation()),
                                                                          side_grasp).X_OG,
                                               rig.method.symmetry)
    fill_common(result, outcome, [X_WO_true0], [rig.method.symmetry])

    def score() -> dict[str, Any]:
        arm = outcome.status.plan.info["arm"]
        return dict(zip(("arm", "outcome", "reason", "translation_error_mm", "rotation_error_deg"),
                        (arm, *score_hold(station, trial.context, 0, arm, X_WO_true0, arm_grasps[arm].X_OG,
                                          rig.method.symmetry, outcome))))

    result = conclude(result, outcome, score, started=start, keep_frames=keep_frames)
    estimate = outcome.status.estimate
    result.recognised = None if estimate is None or not estimate.valid else estimate.details.get("object")
    if result.recognised not in (None, spec.object):
        result.outcome, result.reason = "misrecognised", f"{spec.object} taken for the {result.recognised}"
    return result


def taught_objects(recogniser: Recogniser, grasps: dict[tuple[str, str, str], TaughtGrasp], grasp: str
                   ) -> dict[str, TaughtObject]:
    """Every object ``recogniser`` knows with what the robot was taught for a ``grasp`` (kind) task: its grasps
    of that kind (arm -> grasp), else of its first kind taught (a book has only side grasps)."""
    taught = {}
    for name, method in recogniser.methods.items():
        kinds = sorted({g for (o, g, _) in grasps if o == name}, key=lambda g: (g != grasp, g))
        if kinds:
            arms = {arm: grasps[(name, kinds[0], arm)] for arm in ARMS if (name, kinds[0], arm) in grasps}
            taught[name] = TaughtObject(arms, method.symmetry, name)
    return taught


def fill_common(result: TrialResult, outcome: TrialOutcome, X_WO_true0: list[RigidTransform],
                 symmetries: list[Symmetry]) -> None:
    """Perception, planning-scene and planning figures, and the planner's own failure, into ``result``."""
    status = outcome.status
    if status.estimate is not None:
        result.perception_s = status.estimate.details.get("latency_s")
    errors = [pose_error(e.X_WO, X, symmetry) for e, X, symmetry in zip(status.estimates, X_WO_true0, symmetries)
              if e.valid]
    if errors:
        result.estimate_error_mm = max(e[0] for e in errors) * 1000.0
        result.estimate_error_deg = float(np.degrees(max(e[1] for e in errors)))
    result.planning_s = status.planning_wall_s
    result.looks = sum(1 for mode, _ in status.history if mode == "look")
    info = status.plan.info if status.plan is not None else status.failure.info if status.failure else {}
    result.planning_scene_s = info.get("scene", {}).get("planning_scene_s")
    result.obstacles = info.get("scene", {}).get("obstacles")
    if status.mode == Mode.FAILED:
        result.outcome, result.reason = status.failure.outcome, status.failure.reason
        result.arm = status.failure.info.get("arm")
    elif status.mode != Mode.DONE:
        result.outcome, result.reason = "timeout", f"planner still in {status.mode.value}"
    else:
        done_time = next(t for mode, t in status.history if mode == Mode.DONE.value)
        result.grasp_done_after_pose_s = done_time - status.pose_time


def score_hold(station: Station, context: Context, index: int, arm: str, X_WO_true0: RigidTransform,
               X_OG_taught: RigidTransform, symmetry: Symmetry, outcome: TrialOutcome
               ) -> tuple[str, str, float, float]:
    """Outcome, reason and achieved-vs-taught error (mm, deg) of ``arm``'s grasp of held object ``index``
    after the lift: a ``collision`` if the contact monitor saw a robot link touch anything but the object at
    its fingers; ``dropped`` if the hand-over failed (pushed out of a hand, or never let go) or the object did
    not rise with the gripper; else success when within SUCCESS_TOLERANCE of the taught X_OG (or an
    equivalent under the object's symmetry)."""
    plant_context = station.plant_context(context)
    X_WO = station.holds[index].object.CalcPoseInWorld(plant_context)
    tool = station.scenario.robots[ROBOT].arms[arm].tool_frame
    X_OG = X_WO.inverse() @ station.plant.GetFrameByName(tool).CalcPoseInWorld(plant_context)
    errors = [pose_error(X_OG, X) for X in symmetric_variants(X_OG_taught, symmetry, steps=360)]
    translation, rotation = min(errors, key=lambda e: e[0] / SUCCESS_TOLERANCE[0] + e[1] / SUCCESS_TOLERANCE[1])
    figures = (translation * 1000.0, float(np.degrees(rotation)))
    lifted = X_WO.translation()[2] - X_WO_true0.translation()[2]
    if outcome.contact is not None:
        return "collision", str(outcome.contact), *figures
    if (hand_over := outcome.hand_overs[index].failure()) is not None:
        return "dropped", hand_over, *figures
    if lifted < 0.5 * LIFT_HEIGHT or np.linalg.norm(X_OG.translation()) > 0.15:
        return "dropped", f"object rose {lifted * 100:.1f} cm", *figures
    if translation > SUCCESS_TOLERANCE[0] or rotation > SUCCESS_TOLERANCE[1]:
        return "misaligned", f"{figures[0]:.1f} mm, {figures[1]:.1f} deg off", *figures
    return "success", "", *figures
