"""The drivers a scenario gives each robot (no postponed annotations here: Drake's YAML reader needs real
types). The station reads them to configure the plant's PD actuators (:mod:`drake_grasp.control.joint_pd`)."""

import dataclasses as dc


@dc.dataclass
class GripperDriver:
    """A parallel gripper: two prismatic finger joints (opening = q1 - q0), position-controlled."""

    joints: list[str] = dc.field(default_factory=list)
    kp: float = 2000.0
    kd: float = 40.0


@dc.dataclass
class ArmDriver:
    """An arm: its joints (in order), its tool frame and the gripper it carries."""

    joints: list[str] = dc.field(default_factory=list)
    tool_frame: str = ""
    gripper: str = ""


@dc.dataclass
class RobotDriver:
    """Joint-level PD control of one model instance.

    Every actuated joint of the model that is not a gripper finger takes a position command. ``kp``/``kd``
    apply to all of them, ``gains`` overrides them per joint (``[kp, kd]``). With ``gravity_compensated``
    the robot's own links feel no gravity (a perfectly gravity-compensating controller); payloads and
    contacts still load the joints. With ``encoder_offsets``, under realistic sensing each posture joint's
    encoder reads off by the robot's own fixed offset, drawn from ``encoder_seed``
    (:mod:`drake_grasp.perception.sensing`), and the PD servos the reading; ``encoder_calibration`` (joint name
    to rad or m: what a kinematic calibration measured, ``calibrate``'s ``encoders.yaml``) the driver takes off
    each reading, as a PR2's calibrated joint offsets.
    """

    model: str = ""
    kp: float = 600.0
    kd: float = 60.0
    gains: dict[str, list[float]] = dc.field(default_factory=dict)
    gravity_compensated: bool = True
    encoder_offsets: bool = False
    encoder_seed: int = 0  # which robot: its encoders' offsets
    encoder_calibration: dict[str, float] = dc.field(default_factory=dict)
    arms: dict[str, ArmDriver] = dc.field(default_factory=dict)
    grippers: dict[str, GripperDriver] = dc.field(default_factory=dict)
