"""Joint-level PD control through the MultibodyPlant's own PD actuators (implicit in SAP, effort-limited).

Each robot takes a position command for its posture joints and an opening command for each gripper;
:func:`add_robot_drivers` turns them into the plant's desired-state input for that model instance, and a
commanded acceleration into inverse-dynamics torques, with Drake's own systems. A command input nothing drives
holds the robot's home posture (:func:`command_defaults`, fixed by the station's ``initialize``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, PdControllerGains
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import BasicVector, Context, DiagramBuilder, InputPort, LeafSystem
from pydrake.systems.primitives import MatrixGain, Multiplexer

from drake_grasp.control.drivers import RobotDriver
from drake_grasp.errors import UserError


@dataclass(frozen=True)
class RobotLayout:
    """Where each commanded quantity of one robot sits in its model instance's actuator order."""

    name: str
    model: ModelInstanceIndex
    actuated_joints: list[str]  # in actuator order
    posture_joints: list[str]  # actuated joints that are not gripper fingers, in actuator order
    grippers: dict[str, tuple[int, int]]  # gripper -> (index of l finger, index of r finger) in actuator order
    home: np.ndarray  # posture joints' default positions
    home_openings: dict[str, float]
    position_slices: np.ndarray  # index of each actuated joint in the model instance's q vector
    velocity_slices: np.ndarray  # ... and in its v vector

    def posture_actuator_indices(self) -> list[int]:
        """Where each posture joint sits in the actuator order (``planning.ik.posture_indices``: in the plant's q)."""
        return [self.actuated_joints.index(j) for j in self.posture_joints]


def configure_robot(plant: MultibodyPlant, name: str, driver: RobotDriver, source: str = "scenario") -> RobotLayout:
    """Set PD gains on the robot's actuators (plant finalized) and return its command layout."""
    model = plant.GetModelInstanceByName(driver.model)
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices(model)]
    if not actuators:
        raise UserError(f"{source}: 'robots.{name}.model': model '{driver.model}' has no actuated joints")
    joints = [a.joint().name() for a in actuators]
    finger_joints = {j for g in driver.grippers.values() for j in g.joints}
    for key, names in [(f"robots.{name}.grippers", finger_joints), (f"robots.{name}.gains", driver.gains)]:
        for joint in names:
            if joint not in joints:
                raise UserError(f"{source}: '{key}': '{joint}' is not an actuated joint of '{driver.model}'")
    for arm, spec in driver.arms.items():
        for joint in spec.joints:
            if joint not in joints:
                raise UserError(f"{source}: 'robots.{name}.arms.{arm}.joints': '{joint}' is not an actuated joint")
        if spec.tool_frame and not plant.HasFrameNamed(spec.tool_frame, model):
            raise UserError(f"{source}: 'robots.{name}.arms.{arm}.tool_frame': no frame '{spec.tool_frame}'")
    finger_gains = {j: (g.kp, g.kd) for g in driver.grippers.values() for j in g.joints}
    for actuator, joint in zip(actuators, joints):
        kp, kd = driver.gains.get(joint) or finger_gains.get(joint) or (driver.kp, driver.kd)
        actuator.set_controller_gains(PdControllerGains(p=kp, d=kd))
    q0 = np.array([plant.get_joint(a.joint().index()).default_positions()[0] for a in actuators])
    posture = [j for j in joints if j not in finger_joints]
    grippers = {g: (joints.index(s.joints[0]), joints.index(s.joints[1])) for g, s in driver.grippers.items()}
    # Indices of each actuated joint within the model instance's own q and v vectors.
    q_local = {int(g): i for i, g in enumerate(plant.GetPositionsFromArray(model, np.arange(plant.num_positions())))}
    v_local = {int(g): i for i, g in enumerate(plant.GetVelocitiesFromArray(model, np.arange(plant.num_velocities())))}
    return RobotLayout(
        name=name,
        model=model,
        actuated_joints=joints,
        posture_joints=posture,
        grippers=grippers,
        home=np.array([q0[joints.index(j)] for j in posture]),
        home_openings={g: float(q0[right] - q0[left]) for g, (left, right) in grippers.items()},
        position_slices=np.array([q_local[a.joint().position_start()] for a in actuators]),
        velocity_slices=np.array([v_local[a.joint().velocity_start()] for a in actuators]),
    )


def desired_state_gain(layout: RobotLayout) -> np.ndarray:
    """The matrix D with desired state = D [posture q; posture v; one opening w per gripper]: the plant's
    actuators of the model instance, positions then velocities; a finger pair at opening w commanded to
    q0 = -w/2, q1 = +w/2, the fingers' velocities zero."""
    posture = layout.posture_actuator_indices()
    n, n_act = len(posture), len(layout.actuated_joints)
    D = np.zeros((2 * n_act, 2 * n + len(layout.grippers)))
    for i, actuator in enumerate(posture):
        D[actuator, i] = D[n_act + actuator, n + i] = 1.0
    for k, (left, right) in enumerate(layout.grippers.values()):
        D[left, 2 * n + k], D[right, 2 * n + k] = -0.5, 0.5
    return D


def add_robot_drivers(builder: DiagramBuilder, plant: MultibodyPlant, layout: RobotLayout) -> dict[str, InputPort]:
    """One robot's command path, from Drake's own systems (nothing in Python at every step); its input ports by
    the station port name's suffix (those of :func:`command_defaults`), for the station to export:

    * the posture command (``position``, ``velocity``: a trajectory's value and derivative, so that the PD does not
      lag behind a moving command) and the gripper openings -> a Multiplexer -> :func:`desired_state_gain` -> the
      plant's desired state for the model instance (its PD actuators, implicit in SAP);
    * the posture's commanded ``acceleration`` -> Drake's ``InverseDynamics`` of the plant, tau = M(q) vd + C(q, v) v
      - tau_g(q) + the joints' damping (tau_g is zero on a gravity-compensated robot's links; a robot whose links
      feel gravity is held up by it) -> its actuators' rows -> the plant's actuation input, added to the PD's
      output by the plant, so that the PD corrects only what the model misses and the arm keeps to its path while
      it brakes.
    """
    name, posture = layout.name, layout.posture_actuator_indices()
    n = len(posture)
    mux = builder.AddNamedSystem(f"{name}_command", Multiplexer([n, n] + [1] * len(layout.grippers)))
    desired = builder.AddNamedSystem(f"{name}_desired_state", MatrixGain(desired_state_gain(layout)))
    builder.Connect(mux.get_output_port(), desired.get_input_port())
    builder.Connect(desired.get_output_port(), plant.get_desired_state_input_port(layout.model))
    # The model's actuators' rows of the plant's v: the feedforward's torques are taken from there, and the
    # posture's accelerations put there.
    actuators = plant.GetJointActuatorIndices(layout.model)
    on_actuators = np.zeros((len(actuators), plant.num_velocities()))
    velocity_of = [plant.get_joint_actuator(i).joint().velocity_start() for i in actuators]
    on_actuators[np.arange(len(actuators)), velocity_of] = 1.0
    acceleration = builder.AddNamedSystem(f"{name}_acceleration", MatrixGain(on_actuators[posture].T))
    inverse_dynamics = builder.AddNamedSystem(f"{name}_inverse_dynamics", InverseDynamics(plant))
    builder.Connect(plant.get_state_output_port(), inverse_dynamics.get_input_port_estimated_state())
    builder.Connect(acceleration.get_output_port(), inverse_dynamics.get_input_port_desired_acceleration())
    feedforward = builder.AddNamedSystem(f"{name}_feedforward", MatrixGain(on_actuators))
    builder.Connect(inverse_dynamics.get_output_port_generalized_force(), feedforward.get_input_port())
    builder.Connect(feedforward.get_output_port(), plant.get_actuation_input_port(layout.model))
    return {"position_command": mux.get_input_port(0), "velocity_command": mux.get_input_port(1),
            **{f"{g}_opening_command": mux.get_input_port(2 + k) for k, g in enumerate(layout.grippers)},
            "acceleration_command": acceleration.get_input_port()}


def command_defaults(layout: RobotLayout) -> dict[str, np.ndarray]:
    """What a robot's command inputs (:func:`add_robot_drivers`) hold when nothing drives them: its home posture
    at rest, its grippers at their home openings."""
    n = len(layout.posture_joints)
    return {"position_command": layout.home, "velocity_command": np.zeros(n), "acceleration_command": np.zeros(n),
            **{f"{g}_opening_command": np.array([w]) for g, w in layout.home_openings.items()}}


class RobotStateDemux(LeafSystem):
    """A model instance's state -> posture joint positions, velocities and gripper openings."""

    def __init__(self, layout: RobotLayout, num_positions: int, num_velocities: int):
        super().__init__()
        self._layout = layout
        self._nq = num_positions
        posture = layout.posture_actuator_indices()
        self._q_index = layout.position_slices[posture]
        self._v_index = layout.velocity_slices[posture]
        self._state = self.DeclareVectorInputPort("state", num_positions + num_velocities)
        self.DeclareVectorOutputPort("position", len(posture), self._calc_position)
        self.DeclareVectorOutputPort("velocity", len(posture), self._calc_velocity)
        for gripper, (left, right) in layout.grippers.items():
            ql, qr = layout.position_slices[left], layout.position_slices[right]
            self.DeclareVectorOutputPort(
                f"{gripper}_opening", 1,
                lambda context, output, ql=ql, qr=qr: output.SetAtIndex(
                    0, self._state.Eval(context)[qr] - self._state.Eval(context)[ql]),
            )

    def _calc_position(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._state.Eval(context)[self._q_index])

    def _calc_velocity(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._state.Eval(context)[self._nq + self._v_index])
