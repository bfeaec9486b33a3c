"""Joint-level PD control through the MultibodyPlant's own PD actuators (implicit in SAP, effort-limited).

Each robot takes a position command for its posture joints and an opening command for each gripper;
:class:`JointCommandMux` turns them into the plant's desired-state input for that model instance.
An unconnected command input holds the robot's home posture (its default joint positions).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, MultibodyForces, PdControllerGains
from pydrake.systems.framework import BasicVector, Context, LeafSystem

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


class JointCommandMux(LeafSystem):
    """Posture command (``position``) and gripper openings (``<gripper>_opening``) -> desired state.

    The desired state is ordered as the plant's actuators of the model instance, positions then velocities:
    the posture's from the optional ``velocity`` input (a trajectory's derivative, so that the PD does not lag
    behind a moving command), zero when it is not connected and for the fingers; a finger pair at opening w
    is commanded to q0 = -w/2, q1 = +w/2.
    """

    def __init__(self, layout: RobotLayout):
        super().__init__()
        self._layout = layout
        self._posture = layout.posture_actuator_indices()
        n = len(layout.actuated_joints)
        self._position = self.DeclareVectorInputPort("position", len(self._posture))
        self._velocity = self.DeclareVectorInputPort("velocity", len(self._posture))
        self._openings = {
            g: self.DeclareVectorInputPort(f"{g}_opening", 1) for g in layout.grippers
        }
        self.DeclareVectorOutputPort("desired_state", 2 * n, self._calc_desired_state)

    def _calc_desired_state(self, context: Context, output: BasicVector) -> None:
        layout = self._layout
        q = np.zeros(len(layout.actuated_joints))
        position = self._position.Eval(context) if self._position.HasValue(context) else layout.home
        q[self._posture] = position
        for gripper, (left, right) in layout.grippers.items():
            port = self._openings[gripper]
            width = port.Eval(context)[0] if port.HasValue(context) else layout.home_openings[gripper]
            q[left], q[right] = -width / 2, width / 2
        v = np.zeros_like(q)
        if self._velocity.HasValue(context):
            v[self._posture] = self._velocity.Eval(context)
        output.SetFromVector(np.concatenate([q, v]))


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


class InverseDynamicsFeedforward(LeafSystem):
    """The torques that make a robot follow a commanded acceleration: tau = M(q) qdd + C(q, v) v (inverse
    dynamics of the robot's own links; it is gravity-compensated), on its actuators, added to the joint PD's
    output by the plant, so that the PD corrects only what the model misses and the arm keeps to its path while
    it brakes. Inputs ``state`` (the model instance's q and v) and ``acceleration`` (the posture joints'
    commanded accelerations; optional, zero torques when not connected); output ``actuation``."""

    def __init__(self, plant: MultibodyPlant, layout: RobotLayout):
        super().__init__()
        self._plant, self._layout = plant, layout
        self._context = plant.CreateDefaultContext()
        self._forces = MultibodyForces(plant)
        actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices(layout.model)]
        self._actuator_velocity = np.array([a.joint().velocity_start() for a in actuators])
        self._posture = layout.posture_actuator_indices()
        nq, nv = plant.num_positions(layout.model), plant.num_velocities(layout.model)
        self._nq = nq
        self._state = self.DeclareVectorInputPort("state", nq + nv)
        self._acceleration = self.DeclareVectorInputPort("acceleration", len(self._posture))
        self.DeclareVectorOutputPort("actuation", len(actuators), self._calc)

    def _calc(self, context: Context, output: BasicVector) -> None:
        if not self._acceleration.HasValue(context):
            output.SetFromVector(np.zeros(len(self._actuator_velocity)))
            return
        state = self._state.Eval(context)
        plant, model = self._plant, self._layout.model
        plant.SetPositions(self._context, model, state[:self._nq])
        plant.SetVelocities(self._context, model, state[self._nq:])
        vdot = np.zeros(plant.num_velocities())
        vdot[self._actuator_velocity[self._posture]] = self._acceleration.Eval(context)
        tau = plant.CalcInverseDynamics(self._context, vdot, self._forces)
        output.SetFromVector(tau[self._actuator_velocity])
