"""``drake-grasp teach``: record a taught grasp as the paper does (section V-A, eq. 3).

The object sits on the tripod in front of the arm; the teacher's demonstrated gripper placement
(:mod:`drake_grasp.pipelines.trained_grasp.demonstrations`) is reached by IK, as a person would jog the arm there; the
system then records X_BO from vision and X_BG from the arm's forward kinematics, and X_OG = X_BO^-1 X_BG.
Teaching senses as the trials do (realistic sensing, a teaching session's ``seed``): the head camera's noisy
frame, seen through the camera the robot believes in (its calibration on the head as its encoders put it,
refined from the floor), and X_BG from the arm's encoders, each off by the robot's own offset; so a taught grasp
carries the errors of real teaching, and the robot grasps with the encoders it was taught with.

With ``--interactive`` (:class:`InteractiveTeacher`) the teacher jogs the wrist there with Meshcat sliders
instead and presses a button to record.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from datetime import UTC, datetime

import numpy as np
from pydrake.geometry import Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.tree import Frame
from pydrake.systems.framework import Context

from drake_grasp.catalogue import ARMS
from drake_grasp.errors import UserError
from drake_grasp.grasping.taught import TaughtGrasp
from drake_grasp.grasping.transforms import grasp_pose, pregrasp_pose, taught_relative_grasp
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.camera_pose import refine_camera_pose
from drake_grasp.perception.sensing import EXPOSURE_RANGE, camera_colour, encoder_reading, kinect_depth
from drake_grasp.pipelines.trained_grasp.trial import (
    CAMERA,
    FLOOR,
    HEAD_CAMERA,
    PREGRASP_DISTANCE,
    ROBOT,
    held_object,
    look_at,
    object_kind,
    place_object,
    trial_rig,
)
from drake_grasp.planning.ik import IkOptions, IkResult, plant_positions, posture_indices, solve_arm_ik
from drake_grasp.planning.scene import PlanningScene
from drake_grasp.poses import pose_error
from drake_grasp.scenarios.station import Station
from drake_grasp.visualization.meshcat import draw_triad

TEACHING_STREAM = 7  # a teaching session's random stream beside its seed (trials draw theirs by (seed, trial))


def teaching_pose(object_name: str, arm: str) -> RigidTransform:
    """Where the object is held while teaching: in front of the arm, tools across the robot, books facing it."""
    sign = -1.0 if arm == "right" else 1.0
    p_WO = [0.55, sign * 0.22, 0.95]
    if object_kind(object_name) == "book":
        # The cover faces the robot, tilted back 40 deg towards the head camera.
        x_O, z_O = np.array([0.0, sign, 0.0]), np.array([-np.cos(0.7), 0.0, np.sin(0.7)])
        return RigidTransform(RotationMatrix(np.column_stack([x_O, np.cross(z_O, x_O), z_O])), p_WO)
    return RigidTransform(RotationMatrix.MakeZRotation(np.pi / 2), p_WO)


@dataclass
class TeachingScene:
    """A teaching session's set-up: the object on the tripod at X_WO, seen by the head camera at X_BO (the
    base B is the world here), and the robot whose posture the teacher moves."""

    object_name: str
    grasp: str
    arm: str
    station: Station
    planning: PlanningScene  # the rig's, where the arm's IK runs
    context: Context  # station context: the posture shown and recorded
    X_WO: RigidTransform  # where the object is (the tripod's pose)
    X_BO: RigidTransform  # where vision puts it
    X_OG_demo: RigidTransform  # the demonstrated grasp
    options: IkOptions
    seed: int = 0  # the teaching session's: its sensor noise

    @property
    def X_WG_demo(self) -> RigidTransform:
        """The teacher's gripper placement on the object as it is."""
        return grasp_pose(self.X_WO, self.X_OG_demo)

    @property
    def tool(self) -> Frame:
        return self.station.plant.GetFrameByName(self.station.scenario.robots[ROBOT].arms[self.arm].tool_frame)

    def reach(self, X_WG: RigidTransform) -> IkResult:
        """IK for the arm from its current posture to put G at ``X_WG``; on success the robot takes the posture."""
        ik = solve_arm_ik(self.planning, plant_positions(self.station, self.context), (ROBOT, self.arm), X_WG,
                          self.options)
        if ik.success:
            plant, plant_context = self.station.plant, self.station.plant_context(self.context)
            q = plant.GetPositions(plant_context)
            q[posture_indices(self.station, ROBOT)] = ik.q
            plant.SetPositions(plant_context, q)
        return ik

    def X_BG(self) -> RigidTransform:
        """The tool frame's pose by forward kinematics of the current posture as the encoders read it."""
        return self.tool.CalcPoseInWorld(read_encoders(self.station, self.context))

    def record(self, how: str) -> TaughtGrasp:
        """Eq. 3 at the current posture: X_OG = X_BO^-1 X_BG. The note gives, for the reader only, how far vision
        and the taught grasp are from the truth."""
        X_OG = taught_relative_grasp(self.X_BO, self.X_BG())
        vision_mm = np.linalg.norm(self.X_BO.translation() - self.X_WO.translation()) * 1000
        taught_mm = pose_error(X_OG, self.X_OG_demo)[0] * 1000
        return TaughtGrasp(self.object_name, self.grasp, self.arm, X_OG, held_object(self.object_name).method_name,
                           datetime.now(UTC).isoformat(timespec="seconds"), ROBOT, "pr2_tripod",
                           f"{how}, realistic sensing (teaching session {self.seed}); vision error at teaching "
                           f"{vision_mm:.2f} mm, the taught grasp {taught_mm:.2f} mm from the demonstration")


def read_encoders(station: Station, context: Context) -> Context:
    """A plant context at the robot's posture in station ``context`` as its encoders read it (every posture joint
    off by the robot's own offset, ``station.encoder_offsets``, as in a trial)."""
    plant = station.plant
    reading = plant.CreateDefaultContext()
    plant.SetPositions(reading, encoder_reading(plant.GetPositions(station.plant_context(context)),
                                                station.encoder_offsets))
    return reading


def sensed_view(station: Station, context: Context, seed: int) -> tuple[np.ndarray, np.ndarray, CameraModel]:
    """The head camera's frame in station ``context`` through realistic sensing's models (colour exposure and
    read noise, Kinect-like depth) and the camera the robot believes took it: the shipped calibration on the
    head as the encoders put it (:func:`read_encoders`), refined from the floor."""
    images = station.render(CAMERA, context)
    rng = np.random.default_rng([seed, TEACHING_STREAM])
    rgb = camera_colour(images["rgb"], rng, rng.uniform(*EXPOSURE_RANGE))
    depth = kinect_depth(images["depth"], rng)
    calibration = CameraModel.from_yaml(HEAD_CAMERA)
    X_WM = station.camera_body(CAMERA).EvalPoseInWorld(read_encoders(station, context))
    camera = calibration.with_pose(X_WM @ calibration.X_MC)
    refined = refine_camera_pose(depth, camera, FLOOR)
    return rgb, np.nan_to_num(depth, nan=0.0), camera.with_pose(refined.X_WC) if refined.refined else camera


def set_up_teaching(object_name: str, grasp: str, arm: str, meshcat: Meshcat | None = None, *,
                    seed: int = 0) -> TeachingScene:
    """Put the object on the tripod in front of ``arm``, the head looking at it, and estimate X_BO from the
    head camera as teaching session ``seed`` senses it (:func:`sensed_view`); with ``meshcat``, the station
    draws there."""
    demonstrations = held_object(object_name).demonstrations
    if arm not in ARMS:
        raise UserError(f"--arm must be {' or '.join(ARMS)} (got '{arm}')")
    if grasp not in demonstrations:
        raise UserError(f"no {grasp} grasp is demonstrated for '{object_name}' (it has: {', '.join(demonstrations)})")
    X_OG_demo = demonstrations[grasp]
    rig = trial_rig("tripod", object_name, meshcat)  # realistic sensing's robot; teaching renders the sensor directly
    station = rig.station
    context = station.diagram.CreateDefaultContext()
    look_at(station, context, arm)
    X_WO = teaching_pose(object_name, arm)
    place_object(station, context, X_WO)
    rgb, depth, camera = sensed_view(station, context, seed)
    estimate = rig.method.estimator.estimate(rgb, depth, camera)
    if not estimate.valid:
        raise UserError(f"teaching {object_name}: the camera does not see it ({estimate.reason})")
    options = IkOptions(position_tolerance=5e-4, orientation_tolerance=np.radians(0.5), allow_contact=(object_name,))
    return TeachingScene(object_name, grasp, arm, station, rig.trial.planning, context, X_WO, estimate.X_WO, X_OG_demo,
                         options, seed)


def teach(object_name: str, grasp: str, arm: str, *, seed: int = 0) -> TaughtGrasp:
    """The teacher puts the gripper on the real object at the demonstrated grasp (the arm gets there by IK); the
    robot senses as in teaching session ``seed``."""
    scene = set_up_teaching(object_name, grasp, arm, seed=seed)
    ik = scene.reach(scene.X_WG_demo)
    if not ik.success:
        raise UserError(f"teaching {object_name} {grasp}: the demonstrated grasp is out of the {arm} arm's reach "
                        f"({ik.reason})")
    return scene.record("taught in simulation")


# ------------------------------------------------------------------------------------------- interactive
SLIDERS = ("G x (m)", "G y (m)", "G z (m)", "G roll (deg)", "G pitch (deg)", "G yaw (deg)")
TRANSLATION_RANGE, TRANSLATION_STEP = 1.0, 0.001  # m
ROTATION_RANGE, ROTATION_STEP = 180.0, 0.5  # deg
RECORD, SNAP, QUIT = "Record grasp", "Snap to demonstration", "Quit"
_PATH = "/teach"


class InteractiveTeacher:
    """Meshcat controls to jog the tool frame G and record the grasp there.

    Six sliders are offsets of G from a pose S, the demonstrated grasp backed off by ``PREGRASP_DISTANCE``
    along the approach: the target is X_WG = X_WS X_SG, with X_SG the translation (x, y, z) in S and the
    rotation RollPitchYaw(roll, pitch, yaw) about G's origin. The arm starts at S, or nearer the grasp along
    the approach (x > 0) where it cannot reach that far back (the wrench's side grasp). Each change solves the
    arm's IK from the current posture; out of reach, the robot keeps its posture, a red ball marks the target
    and the reason goes to stderr. Buttons: record the grasp at the posture shown (vision X_BO, kinematics
    X_BG), snap the sliders to the demonstration, quit.
    """

    def __init__(self, object_name: str, grasp: str, arm: str, meshcat: Meshcat, *, seed: int = 0):
        self.meshcat = meshcat
        self.scene = set_up_teaching(object_name, grasp, arm, meshcat, seed=seed)
        self.X_WS = pregrasp_pose(self.scene.X_WG_demo, PREGRASP_DISTANCE)
        for name in SLIDERS[:3]:
            meshcat.AddSlider(name, -TRANSLATION_RANGE, TRANSLATION_RANGE, TRANSLATION_STEP, 0.0)
        for name in SLIDERS[3:]:
            meshcat.AddSlider(name, -ROTATION_RANGE, ROTATION_RANGE, ROTATION_STEP, 0.0)
        for name in (RECORD, SNAP, QUIT):
            meshcat.AddButton(name)
        self._clicks = {name: meshcat.GetButtonClicks(name) for name in (RECORD, SNAP, QUIT)}
        draw_triad(meshcat, f"{_PATH}/target")
        meshcat.SetObject(f"{_PATH}/target/unreachable", Sphere(0.015), Rgba(1.0, 0.0, 0.0, 0.6))
        draw_triad(meshcat, f"{_PATH}/object_estimate", length=0.05, radius=0.002)
        meshcat.SetTransform(f"{_PATH}/object_estimate", self.scene.X_BO)
        self.quit = False
        self.scene.station.diagram.ForcedPublish(self.scene.context)
        for x in np.linspace(0.0, PREGRASP_DISTANCE, 5):  # start as far back as the arm reaches, at most at S
            offset = np.array([x, 0.0, 0.0, 0.0, 0.0, 0.0])
            if self.scene.reach(self.target(offset)).success:
                break
        self.set_sliders(offset)
        self.jog(self.sliders())

    def target(self, offset: np.ndarray) -> RigidTransform:
        """X_WG for slider values ``offset`` (x, y, z in m; roll, pitch, yaw in deg)."""
        return self.X_WS @ RigidTransform(RollPitchYaw(np.radians(offset[3:])), offset[:3])

    def sliders(self) -> np.ndarray:
        return np.array([self.meshcat.GetSliderValue(name) for name in SLIDERS])

    def set_sliders(self, offset: np.ndarray) -> None:
        for name, value in zip(SLIDERS, offset):
            self.meshcat.SetSliderValue(name, float(value))

    def jog(self, offset: np.ndarray) -> IkResult:
        """Bring G to the target of ``offset`` by IK and show the result."""
        self.offset = np.array(offset, dtype=float)
        X_WG = self.target(self.offset)
        self.meshcat.SetTransform(f"{_PATH}/target", X_WG)
        ik = self.scene.reach(X_WG)
        self.meshcat.SetProperty(f"{_PATH}/target/unreachable", "visible", not ik.success)
        if ik.success:
            self.scene.station.diagram.ForcedPublish(self.scene.context)
        else:
            print(f"teach: target out of reach, keeping the last posture ({ik.reason})", file=sys.stderr, flush=True)
        self.last_ik = ik
        return ik

    def snap_to_demonstration(self) -> IkResult:
        """Set the sliders to the demonstrated grasp and go there."""
        X_SG = self.X_WS.inverse() @ self.scene.X_WG_demo
        self.set_sliders(np.concatenate([X_SG.translation(), np.degrees(RollPitchYaw(X_SG.rotation()).vector())]))
        return self.jog(self.sliders())

    def record(self) -> TaughtGrasp:
        """The taught grasp at the posture shown."""
        return self.scene.record("taught by jogging in Meshcat")

    def _pressed(self, button: str) -> bool:
        clicks = self.meshcat.GetButtonClicks(button)
        pressed, self._clicks[button] = clicks > self._clicks[button], clicks
        return pressed

    def step(self) -> TaughtGrasp | None:
        """Read the controls once: quit (sets ``quit``), snap, jog to changed sliders, then record if asked."""
        if self._pressed(QUIT):
            self.quit = True
            return None
        if self._pressed(SNAP):
            self.snap_to_demonstration()
        offset = self.sliders()
        if not np.array_equal(offset, self.offset):
            self.jog(offset)
        return self.record() if self._pressed(RECORD) else None

    def run(self, poll_s: float = 0.05, timeout_s: float | None = None) -> TaughtGrasp | None:
        """Poll the controls until a grasp is recorded (returned) or Quit is pressed (None); UserError when
        ``timeout_s`` passes first."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            grasp = self.step()
            if grasp is not None or self.quit:
                return grasp
            if deadline is not None and time.monotonic() > deadline:
                raise UserError(f"no grasp recorded within --timeout {timeout_s:g} s; nothing written")
            time.sleep(poll_s)
