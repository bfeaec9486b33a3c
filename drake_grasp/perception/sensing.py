"""Realistic sensing: what a real RGB-D head camera and a robot's encoders give, instead of the simulator's truth.

A scenario's ``sensing`` is ``"ideal"`` (rendered images and the camera's true pose, for debugging) or
``"realistic"`` (the default of every grasp trial). Realistic sensing is three models, each seeded per trial
(:func:`set_sensing_seed`) and per frame, so a trial's images are a pure function of (seed, trial):

* **Depth** (:func:`kinect_depth`), a Kinect v1-like structured-light sensor: axial noise growing with the
  square of range (Nguyen, Izadi and Lovell, "Modeling Kinect Sensor Noise for Improved 3D Reconstruction
  and Tracking", 3DIMPVT 2012: sigma_z = 1.2 mm + 1.9 mm/m^2 (z - 0.4 m)^2), lateral noise (a pixel at a
  depth edge takes a neighbour's depth, about 0.8 px), dropouts (half the pixels at depth discontinuities,
  where the projector is shadowed, and 1 % of all pixels), and quantisation of disparity to 1/8 pixel
  (a step of z^2 / (8 f b), f b = 43.5 px m: 2.9 mm at 1 m).
* **Colour** (:func:`camera_colour`): an exposure gain per trial (0.85-1.15, auto-exposure settling
  differently each time) and per frame (+-2 %), and Gaussian read noise of 2 grey levels.
* **Encoders** (:func:`encoder_offsets`): a robot's encoders each read off by a fixed offset, the robot's own
  (drawn once from its driver's ``encoder_seed``: standard deviation 0.2 deg for a revolute joint, 0.5 mm for a
  prismatic one such as the PR2's torso lift). A robot whose scenario driver says ``encoder_offsets`` reads every
  posture joint so (its ``position_measured`` and ``state``), and its PD servos the reading, so each joint
  settles off its command by its offset while the robot believes it there. The offsets belong to the robot, not
  to a trial: what it is taught on it carries the same errors it grasps with (the paper's relative grasps).
* **Camera pose** (:class:`KinematicCameraPose`): the camera's pose as the robot knows it, forward kinematics
  of its measured joint positions (the same offsets on the joints from the world to the camera: the PR2
  head's torso lift, pan and tilt), and a mounting calibration error of the camera's position (2 mm) per
  trial; a camera fixed to the world gets the mounting error alone.

The simulator's own images and pose stay available (``<camera>.X_WC_frame``) for scoring only.
"""

from __future__ import annotations

import zlib

import cv2
import numpy as np
from pydrake.common.value import AbstractValue, Value
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Body, Joint
from pydrake.systems.framework import BasicVector, Context, LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U

from drake_grasp.profiling import Stopwatch

SENSING_MODES = ("ideal", "realistic")
ENCODER_SIGMA = {"revolute": np.radians(0.2), "prismatic": 0.0005}  # rad, m: per joint, per trial
MOUNT_SIGMA = 0.002 / np.sqrt(3)  # m per axis (2 mm in all): the camera's mounting calibration, per trial
EXPOSURE_RANGE = (0.85, 1.15)  # per-trial exposure gain
FRAME_GAIN_SIGMA = 0.02  # per-frame gain jitter
READ_NOISE = 2.0  # grey levels
DISPARITY_SCALE = 43.5  # px m: focal length times baseline of a Kinect v1 (580 px x 7.5 cm)
DISPARITY_STEP = 1.0 / 8.0  # px


def kinect_depth(depth: np.ndarray, rng: np.random.Generator, edge_jump_m: float = 0.05, dropout: float = 0.01,
                 quantise: bool = True, lateral: bool = True) -> np.ndarray:
    """A noisy copy of ``depth`` (HxW float32 metres, NaN/0/inf = no return) with NaN for no return."""
    valid = np.isfinite(depth) & (depth > 0)
    filled = np.where(valid, depth, 0.0).astype(np.float32)
    kernel = np.ones((3, 3), np.uint8)
    jump = cv2.dilate(filled, kernel) - cv2.erode(np.where(valid, filled, 1e3).astype(np.float32), kernel)
    edge = jump > edge_jump_m
    if lateral:
        # At an edge the measured boundary wanders by about a pixel: such a pixel takes a random neighbour's depth.
        rows, cols = np.nonzero(edge & (rng.random(edge.shape) < 0.5))
        shift_r = np.clip(rows + rng.integers(-1, 2, rows.size), 0, depth.shape[0] - 1)
        shift_c = np.clip(cols + rng.integers(-1, 2, cols.size), 0, depth.shape[1] - 1)
        filled[rows, cols] = filled[shift_r, shift_c]
        valid[rows, cols] = valid[shift_r, shift_c]
    sigma = 0.0012 + 0.0019 * (filled - 0.4) ** 2
    z = np.where(valid, filled + rng.normal(size=filled.shape).astype(np.float32) * sigma, np.nan).astype(np.float32)
    if quantise:
        with np.errstate(divide="ignore", invalid="ignore"):
            disparity = np.round(DISPARITY_SCALE / z / DISPARITY_STEP) * DISPARITY_STEP
            z = np.where(disparity > 0, DISPARITY_SCALE / disparity, np.nan).astype(np.float32)
    lost = (edge & (rng.random(z.shape) < 0.5)) | (rng.random(z.shape) < dropout)
    z[lost] = np.nan
    return z


def kinect_noise(depth: np.ndarray, rng: np.random.Generator, edge_jump_m: float = 0.05,
                 dropout: float = 0.01) -> np.ndarray:
    """Axial noise and dropouts only (eval-pose's ``--depth-noise kinect``, as its published figures)."""
    return kinect_depth(depth, rng, edge_jump_m, dropout, quantise=False, lateral=False)


def camera_colour(rgb: np.ndarray, rng: np.random.Generator, exposure: float) -> np.ndarray:
    """A noisy copy of ``rgb`` (HxWxC uint8; an alpha channel is kept): ``exposure`` gain times a per-frame
    jitter, plus read noise."""
    gain = exposure * (1.0 + FRAME_GAIN_SIGMA * rng.standard_normal())
    channels = rgb[..., :3].astype(np.float32) * gain + rng.normal(0.0, READ_NOISE, rgb[..., :3].shape)
    out = rgb.copy()
    out[..., :3] = np.clip(np.rint(channels), 0, 255).astype(np.uint8)
    return out


def _trial_rng(seed: np.ndarray, *stream: int) -> np.random.Generator:
    return np.random.default_rng([int(s) for s in seed] + list(stream))


class _SeededSystem(LeafSystem):
    """A system with a per-trial seed parameter (two integers, e.g. (seed, trial)); see :func:`set_sensing_seed`."""

    def __init__(self) -> None:
        super().__init__()
        self._seed = self.DeclareNumericParameter(BasicVector([0.0, 0.0]))

    def seed(self, context: Context) -> np.ndarray:
        return np.rint(context.get_numeric_parameter(self._seed).get_value()).astype(np.int64)

    def set_seed(self, context: Context, seed: tuple[int, int]) -> None:
        context.get_mutable_numeric_parameter(self._seed).SetFromVector(np.asarray(seed, float))


class NoisyImage(_SeededSystem):
    """A camera image (``image`` in) as the realistic sensor gives it (``image`` out): ``kind`` "rgb" or
    "depth". Placed before the camera's frame hold, so it runs once per frame; ``fps`` numbers the frames."""

    def __init__(self, kind: str, model: AbstractValue, fps: float, offset: float = 0.0,
                 stopwatch: Stopwatch | None = None):
        super().__init__()
        self._kind, self._fps, self._offset = kind, fps, offset
        self._stopwatch = stopwatch or Stopwatch()
        self._image = self.DeclareAbstractInputPort("image", model)
        self.DeclareAbstractOutputPort("image", lambda: model.Clone(), self._calc)

    def _calc(self, context: Context, output: AbstractValue) -> None:
        with self._stopwatch.measure("sensing"):  # less the render its input pulls, measured apart
            with self._stopwatch.measure("render"):
                image = self._image.Eval(context)
            self._noisy(context, image, output)

    def _noisy(self, context: Context, image: ImageRgba8U | ImageDepth32F, output: AbstractValue) -> None:
        frame = int(round((context.get_time() - self._offset) * self._fps))
        seed = self.seed(context)
        rng = _trial_rng(seed, 1 if self._kind == "rgb" else 2, frame)
        value = output.get_mutable_value()
        if self._kind == "rgb":
            exposure = _trial_rng(seed, 3).uniform(*EXPOSURE_RANGE)
            value.mutable_data[:] = camera_colour(image.data, rng, exposure)
        else:
            noisy = kinect_depth(image.data[:, :, 0], rng)
            value.mutable_data[:, :, 0] = np.where(np.isfinite(noisy), noisy, 0.0)  # 0: no return, as rendered


def joint_chain(plant: MultibodyPlant, body: Body) -> list[Joint]:
    """The joints from the world to ``body``."""
    parents = {plant.get_joint(j).child_body().index(): plant.get_joint(j) for j in plant.GetJointIndices()}
    joints = []
    while body.index() in parents:
        joint = parents[body.index()]
        joints.append(joint)
        body = joint.parent_body()
    return joints[::-1]


def encoder_offsets(joints: list[Joint], seed: int) -> dict[int, float]:
    """How far each one-degree-of-freedom joint's encoder of a robot reads off (rad or m, by the joint's index in
    the plant's positions): the robot's own offsets, one draw per joint name from the robot's ``seed``."""
    return {joint.position_start(): float(ENCODER_SIGMA[joint.type_name()] * np.random.default_rng(
        [seed, zlib.crc32(joint.name().encode())]).standard_normal()) for joint in joints if has_encoder(joint)}


def encoder_reading(q: np.ndarray, offsets: dict[int, float]) -> np.ndarray:
    """The plant's positions ``q`` as encoders off by ``offsets`` (by position index) read them."""
    q_read = np.array(q, float)
    for index, offset in offsets.items():
        q_read[index] += offset
    return q_read


def has_encoder(joint: Joint) -> bool:
    """Whether ``joint`` is read by one encoder (revolute or prismatic)."""
    return joint.num_positions() == 1 and joint.type_name() in ENCODER_SIGMA


class KinematicCameraPose(_SeededSystem):
    """``X_WC`` as the robot knows it: forward kinematics of the measured plant positions (``state`` in, the
    whole plant's, held with the frames) with its encoders' ``offsets`` (by position: :func:`encoder_offsets`)
    on the joints between the world and the camera body, times a per-trial mounting error of X_BC; ``X_WB``,
    the camera body's pose from the same encoders (for a camera whose mount on it was calibrated)."""

    def __init__(self, plant: MultibodyPlant, body: Body, X_BC: RigidTransform, offsets: dict[int, float]):
        super().__init__()
        self._plant, self._body, self._X_BC = plant, body, X_BC
        self._context = plant.CreateDefaultContext()
        chain = {j.position_start() for j in joint_chain(plant, body)}
        self._offsets = {index: offset for index, offset in offsets.items() if index in chain}
        self._state = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        # Recomputed when the held encoders or the trial's seed change, not at every step.
        depends = {self.input_port_ticket(self._state.get_index()), self.all_parameters_ticket()}
        self.DeclareAbstractOutputPort("X_WC", lambda: Value(RigidTransform()), self._calc,
                                       prerequisites_of_calc=depends)
        self.DeclareAbstractOutputPort("X_WB", lambda: Value(RigidTransform()), self._calc_body,
                                       prerequisites_of_calc=depends)

    def _measured_body(self, context: Context) -> RigidTransform:
        """X_WB from the encoders as read."""
        q = self._state.Eval(context)[:self._plant.num_positions()]
        self._plant.SetPositions(self._context, encoder_reading(q, self._offsets))
        return self._body.EvalPoseInWorld(self._context)

    def _calc(self, context: Context, output: AbstractValue) -> None:
        mount_error = _trial_rng(self.seed(context), 5).normal(0.0, MOUNT_SIGMA, 3)
        output.set_value(self._measured_body(context) @ self._X_BC @ RigidTransform(mount_error))

    def _calc_body(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self._measured_body(context))


def set_sensing_seed(diagram, context: Context, seed: tuple[int, int]) -> None:
    """Seed every realistic-sensing system of station ``diagram`` (its own context) for one trial."""
    for system in diagram.GetSystems():
        if isinstance(system, _SeededSystem):
            system.set_seed(diagram.GetMutableSubsystemContext(system, context), seed)
