"""The contact monitor: the first forbidden contact of a trial and the pushes on the grasp targets, from the plant's contact results."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import Context, LeafSystem, State

from drake_grasp.planning.planner import Mode, PlannerStatus
from drake_grasp.scenarios.station import Station

CONTACT_FORCE = 0.05  # N: a touch lighter than this (solver noise at a grazing contact) is not a contact


@dataclass(frozen=True)
class Contact:
    """The first forbidden contact of a trial: which robot body touched what, when, in which planner mode."""

    robot_body: str
    other_body: str
    time: float
    mode: str

    def __str__(self) -> str:
        return f"{self.robot_body} touched {self.other_body} at {self.time:.3f} s ({self.mode})"


class _Pushes(dict):
    """The largest push on each target body, (N, time). A value: the monitor makes a new one for each change, so
    the copy of its state Drake makes at every step may share it."""

    def __deepcopy__(self, memo: dict) -> _Pushes:
        return self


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
        self._pushes = self.DeclareAbstractState(AbstractValue.Make(_Pushes()))  # target body -> (N, time) at most
        self.DeclarePerStepUnrestrictedUpdateEvent(self._check)

    def _bodies(self, instances: Sequence[str]) -> frozenset[int]:
        return frozenset(int(b) for name in instances
                         for b in self._plant.GetBodyIndices(self._plant.GetModelInstanceByName(name)))

    def set_targets(self, context: Context, instances: Sequence[str]) -> None:
        """This trial's grasp targets (model instance names): the fingers may touch these only."""
        context.get_mutable_abstract_parameter(int(self._targets)).set_value(self._bodies(instances))

    def _allowed(self, robot_body: int, other: int, targets: frozenset[int]) -> bool:
        """Whether robot body ``robot_body`` may touch body ``other``: a finger, a grasp target."""
        return robot_body in self._fingers and other in targets

    def _forces(self, contacts: ContactResults) -> list[tuple[int, int, np.ndarray]]:
        """Each contact of a robot body above CONTACT_FORCE: (body A, body B, the force f_A_W on A). Contacts
        between other bodies (objects resting on the table) are passed over before their forces are read."""
        robot, forces = self._robot_bodies, []
        for i in range(contacts.num_point_pair_contacts()):
            info = contacts.point_pair_contact_info(i)
            a, b = int(info.bodyA_index()), int(info.bodyB_index())
            if a in robot or b in robot:
                f_B_W = info.contact_force()  # contact_force() acts on body B
                if f_B_W @ f_B_W >= CONTACT_FORCE ** 2:
                    forces.append((a, b, -f_B_W))
        for i in range(contacts.num_hydroelastic_contacts()):
            info = contacts.hydroelastic_contact_info(i)
            surface = info.contact_surface()
            a, b = self._body_of_geometry[surface.id_M()], self._body_of_geometry[surface.id_N()]
            if a in robot or b in robot:
                f_A_W = info.F_Ac_W().translational()  # on the body of geometry M
                if f_A_W @ f_A_W >= CONTACT_FORCE ** 2:
                    forces.append((a, b, f_A_W))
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
        mode = self._mode.Eval(context).mode
        pushing = mode in (Mode.PRE_GRASP, Mode.GRASP)
        found = context.get_abstract_state(self._first).get_value() is not None
        if found and not pushing:
            return
        forces = self._forces(self._contacts.Eval(context))
        targets = context.get_abstract_parameter(int(self._targets)).get_value()
        if pushing:
            self._record_pushes(context, state, forces, targets)
        if found:
            return
        for a, b, _ in forces:
            for mine, other in ((a, b), (b, a)):
                if mine in self._robot_bodies and not self._allowed(mine, other, targets):
                    state.get_mutable_abstract_state(self._first).set_value(
                        Contact(self._names[mine], self._names[other], context.get_time(), mode.value))
                    return

    def _record_pushes(self, context: Context, state: State, forces: list[tuple[int, int, np.ndarray]],
                       targets: frozenset[int]) -> None:
        net: dict[int, np.ndarray] = {}
        for a, b, f_A_W in forces:
            if b in targets and a in self._robot_bodies:
                net[b] = net.get(b, 0.0) - f_A_W
            elif a in targets and b in self._robot_bodies:
                net[a] = net.get(a, 0.0) + f_A_W
        if not net:
            return
        pushes = _Pushes(context.get_abstract_state(self._pushes).get_value())
        for body, force in net.items():
            magnitude = float(np.linalg.norm(force))
            if magnitude > pushes.get(body, (0.0, 0.0))[0]:
                pushes[body] = (magnitude, context.get_time())
        state.get_mutable_abstract_state(self._pushes).set_value(pushes)

    def first_contact(self, context: Context) -> Contact | None:
        return context.get_abstract_state(self._first).get_value()
