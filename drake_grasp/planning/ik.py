"""Inverse kinematics of one arm of a station's robot, collision-aware (Drake's InverseKinematics, SNOPT).

Every planner works in the planning context of a :class:`~drake_grasp.planning.scene.PlanningScene`, a private
context of the station diagram made once per rig: the caller's positions (``q_plant``, the plant's q as the
planner believes it) are copied in. While a planner runs,
transient collision filters in that context keep only the pairs whose distance the arm's motion changes
(the arm's links and hand against everything else: the rest of the robot, holders, tables, objects); the
hand may touch the bodies named in ``allow_contact`` (the object being grasped).

Postures are posture vectors of the robot (``RobotLayout.posture_joints`` order), as the station's
``<robot>.position_command`` takes them; only the chosen arm's joints move, every other joint of the plant
stays at its value in the caller's context.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from pydrake.geometry import (
    Box,
    Capsule,
    CollisionFilterDeclaration,
    Cylinder,
    GeometryId,
    GeometrySet,
    QueryObject,
    Role,
    Shape,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.tree import Body
from pydrake.solvers import SnoptSolver, SolutionResult, SolverOptions
from pydrake.systems.framework import Context

from drake_grasp.poses import angle_between
from drake_grasp.scenarios.station import Station

if TYPE_CHECKING:
    from drake_grasp.planning.scene import PlanningScene

DISTANCE_SLACK = 1e-4  # m: how far below min_distance a checked configuration may come (solver tolerance)
_TIGHTER = 0.98  # the solver's share of a pose tolerance
_SNOPT_OPTIONS = SolverOptions()
_SNOPT_OPTIONS.SetOption(SnoptSolver.id(), "Major iterations limit", 100)


@dataclass
class CollisionOptions:
    """Clearance kept by the arm (its links and hand) from everything else."""

    min_distance: float | None = 0.005  # m; None: no collision constraint
    # Bodies the hand (last arm link, palm, fingers) may touch: model instance names ("wrench"), scoped body
    # or collision geometry names ("wrench::body"), or Body objects.
    allow_contact: tuple[str | Body, ...] = ()


@dataclass
class IkOptions(CollisionOptions):
    position_tolerance: float = 0.002  # m, Euclidean
    orientation_tolerance: float = np.deg2rad(2.0)  # rad
    # "full": G's whole orientation; "approach": only the approach axis +x_G (any roll about it);
    # "approach_closing": the closing axis +y_G within orientation_tolerance and the approach axis within
    # approach_tolerance (a 5-DOF arm reaches a top grasp's closing direction but not every tilt of its approach).
    orientation: Literal["full", "approach", "approach_closing"] = "full"
    approach_tolerance: float = np.deg2rad(15.0)  # rad, "approach_closing" only
    restarts: int = 8  # random restarts after the first try from the seed
    seed: int = 0


@dataclass
class IkResult:
    success: bool
    q: np.ndarray  # posture vector: the solution, or the scene's posture on failure
    arm: str  # the arm solved for ("" when no arm of solve_ik_any_arm succeeded)
    solve_time_s: float
    attempts: int  # solver runs
    reason: str = ""  # why it failed


class MovingScene:
    """Arm joints that move (``arm_indices`` in the plant's q, ``arm_in_posture`` in the posture vector) and the
    distance queries their motion needs, in the station's planning context."""

    station: Station
    context: Context
    plant_context: Context
    arm_indices: np.ndarray
    arm_in_posture: np.ndarray
    sweep_radii: np.ndarray
    _moving: list[GeometryId]  # the collision geometries the joints move
    _hands: list[list[GeometryId]]  # each hand's (its pairs within are not checked)

    def _geometries(self, bodies: list) -> list[GeometryId]:
        plant = self.station.plant
        return [g for b in bodies for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))]

    def with_arm(self, q_plant: np.ndarray, q_arm: np.ndarray) -> np.ndarray:
        q = q_plant.copy()
        q[self.arm_indices] = q_arm
        return q

    def set_positions(self, q_plant: np.ndarray) -> None:
        self.station.plant.SetPositions(self.plant_context, q_plant)

    def query_object(self) -> QueryObject:
        return self.station.scene_graph.get_query_output_port().Eval(
            self.station.diagram.GetSubsystemContext(self.station.scene_graph, self.context))

    @contextmanager
    def collisions(self, allow_contact: tuple[str | Body, ...] = ()) -> Iterator[None]:
        """Within the block, the planning context's distance queries see only the pairs that this motion
        changes, less the hands' pairs with ``allow_contact`` and pairs within a hand."""
        scene_graph = self.station.scene_graph
        manager = scene_graph.collision_filter_manager(
            self.station.diagram.GetMutableSubsystemContext(scene_graph, self.context))
        inspector = self.query_object().inspector()
        moving = set(self._moving)
        still = [g for g in inspector.GetAllGeometryIds(Role.kProximity) if g not in moving]
        declaration = CollisionFilterDeclaration().ExcludeWithin(GeometrySet(still))
        allowed = self._resolve(allow_contact)
        for hand in self._hands:
            declaration.ExcludeWithin(GeometrySet(hand))
            if allowed:
                declaration.ExcludeBetween(GeometrySet(hand), GeometrySet(allowed))
        filter_id = manager.ApplyTransient(declaration)
        try:
            yield
        finally:
            manager.RemoveDeclaration(filter_id)

    def _resolve(self, items: tuple[str | Body, ...]) -> list[GeometryId]:
        plant = self.station.plant
        inspector = self.query_object().inspector()
        names = {inspector.GetName(g): g for g in inspector.GetAllGeometryIds(Role.kProximity)}
        geometries: list[GeometryId] = []
        for item in items:
            model, _, body = item.rpartition("::") if isinstance(item, str) else ("", "", "")
            if isinstance(item, Body):
                geometries += plant.GetCollisionGeometriesForBody(item)
            elif plant.HasModelInstanceNamed(item):
                geometries += self._geometries(plant.GetBodyIndices(plant.GetModelInstanceByName(item)))
            elif item in names:
                geometries.append(names[item])
            elif plant.HasModelInstanceNamed(model) and plant.HasBodyNamed(body, plant.GetModelInstanceByName(model)):
                geometries += plant.GetCollisionGeometriesForBody(
                    plant.GetBodyByName(body, plant.GetModelInstanceByName(model)))
            else:
                raise ValueError(f"allow_contact: no model, body or geometry named '{item}'")
        return geometries

    def min_distance(self, q_plant: np.ndarray, max_distance: float) -> tuple[float, str]:
        """Smallest signed distance of the moving pairs (inside :meth:`collisions`) and the pair's names;
        ``(inf, "")`` when no pair is closer than ``max_distance``."""
        self.set_positions(q_plant)
        query = self.query_object()
        pairs = query.ComputeSignedDistancePairwiseClosestPoints(max_distance)
        if not pairs:
            return np.inf, ""
        closest = min(pairs, key=lambda p: p.distance)
        inspector = query.inspector()
        return closest.distance, f"{inspector.GetName(closest.id_A)} / {inspector.GetName(closest.id_B)}"


class ArmScene(MovingScene):
    """One arm of a station's robot in a planning context (:meth:`PlanningScene.arm` makes each once)."""

    def __init__(self, station: Station, context: Context, robot: str, arm: str):
        plant = station.plant
        layout = station.robots[robot]
        driver = station.scenario.robots[robot].arms[arm]
        self.station, self.robot, self.arm = station, robot, arm
        self.context = context
        self.plant_context = station.plant_context(context)
        joints = [plant.GetJointByName(j, layout.model) for j in driver.joints]
        self.arm_indices = np.array([j.position_start() for j in joints])  # in the plant's q
        self.posture_indices = posture_indices(station, robot)
        self.arm_in_posture = np.array([layout.posture_joints.index(j) for j in driver.joints])
        self.lower = plant.GetPositionLowerLimits()[self.arm_indices]
        self.upper = plant.GetPositionUpperLimits()[self.arm_indices]
        self.velocity_limit = plant.GetVelocityUpperLimits()[[j.velocity_start() for j in joints]]
        self._continuous = np.array([j.type_name() == "revolute" for j in joints]) & np.isinf(self.lower) & np.isinf(
            self.upper)
        self.G = plant.GetFrameByName(driver.tool_frame, layout.model)
        self.shoulder = joints[0].frame_on_parent()
        self.reach = self._reach(joints)
        self._moving = self._geometries(plant.GetBodiesKinematicallyAffectedBy([j.index() for j in joints]))
        self._hands = [self._geometries(plant.GetBodiesKinematicallyAffectedBy([joints[-1].index()]))]
        self.sweep_radii = self._sweep_radii(joints)

    def _reach(self, joints: list) -> float:
        """An upper bound on the distance from the first joint to the tool frame: the sum of the distances
        between successive revolute joint origins (fixed on each link) and on to the tool frame."""
        if any(j.type_name() != "revolute" for j in joints):
            return np.inf
        points = [j.frame_on_child().CalcPoseInWorld(self.plant_context).translation() for j in joints]
        points.append(self.G.CalcPoseInWorld(self.plant_context).translation())
        return float(sum(np.linalg.norm(b - a) for a, b in itertools.pairwise(points)))

    def _sweep_radii(self, joints: list) -> np.ndarray:
        """For each arm joint, an upper bound on the distance from its origin to any point of the collision
        geometry it moves, so that a move of dq displaces no arm point by more than ``sweep_radii @ |dq|``:
        the chain of joint origins down to the body's joint, then a sphere about each of its shapes."""
        plant, inspector = self.station.plant, self.query_object().inspector()
        origins = np.array([j.frame_on_child().CalcPoseInWorld(self.plant_context).translation() for j in joints])
        chain = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(origins, axis=0), axis=1))])
        radii = np.zeros(len(joints))
        for i, joint in enumerate(joints):
            for body_index in plant.GetBodiesKinematicallyAffectedBy([joint.index()]):
                # The last arm joint whose motion moves this body is the one it hangs from.
                last = max(k for k in range(i, len(joints))
                           if body_index in plant.GetBodiesKinematicallyAffectedBy([joints[k].index()]))
                for geometry in plant.GetCollisionGeometriesForBody(plant.get_body(body_index)):
                    p_WG = self.query_object().GetPoseInWorld(geometry).translation()
                    extent = np.linalg.norm(p_WG - origins[last]) + _bounding_radius(inspector.GetShape(geometry))
                    radii[i] = max(radii[i], chain[last] - chain[i] + extent)
        return radii

    def shoulder_distance(self, q_plant: np.ndarray, p_WT: np.ndarray) -> float:
        """Distance from the arm's first joint to the point ``p_WT`` with the plant at ``q_plant``."""
        self.set_positions(q_plant)
        return float(np.linalg.norm(p_WT - self.shoulder.CalcPoseInWorld(self.plant_context).translation()))

    def nearest_equivalent(self, q_arm: np.ndarray, q_reference: np.ndarray) -> np.ndarray:
        """``q_arm`` with each unbounded revolute joint turned by whole turns to within half a turn of
        ``q_reference`` (the same configuration)."""
        q = np.array(q_arm, dtype=float)
        q[self._continuous] = q_reference[self._continuous] + np.remainder(
            q[self._continuous] - q_reference[self._continuous] + np.pi, 2 * np.pi) - np.pi
        return q

    def X_WG(self, q_plant: np.ndarray) -> RigidTransform:
        self.set_positions(q_plant)
        return self.G.CalcPoseInWorld(self.plant_context)


class ArmsScene(MovingScene):
    """Several arms of one robot moving together (the PR2's two): their links' pairs with everything else and
    with each other. ``sweep_radii`` bound the relative motion of any two points as well."""

    def __init__(self, scenes: list[ArmScene]):
        first = scenes[0]
        self.station, self.context, self.plant_context = first.station, first.context, first.plant_context
        self.arm_indices = np.concatenate([s.arm_indices for s in scenes])
        self.arm_in_posture = np.concatenate([s.arm_in_posture for s in scenes])
        self.sweep_radii = np.concatenate([s.sweep_radii for s in scenes])
        self._moving = [g for s in scenes for g in s._moving]
        self._hands = [hand for s in scenes for hand in s._hands]


def _bounding_radius(shape: Shape) -> float:
    """Radius of a sphere about the shape's origin that contains it."""
    if isinstance(shape, Box):
        return float(np.linalg.norm(shape.size()) / 2)
    if isinstance(shape, Cylinder):
        return float(np.hypot(shape.radius(), shape.length() / 2))
    if isinstance(shape, Sphere):
        return float(shape.radius())
    if isinstance(shape, Capsule):
        return float(shape.radius() + shape.length() / 2)
    raise NotImplementedError(f"no bounding radius for a {type(shape).__name__} on a robot arm")


def posture_indices(station: Station, robot: str) -> np.ndarray:
    """Where each entry of ``robot``'s posture vector sits in the plant's q."""
    layout = station.robots[robot]
    return np.array([station.plant.GetJointByName(j, layout.model).position_start() for j in layout.posture_joints])


def plant_positions(station: Station, context: Context) -> np.ndarray:
    """A copy of the plant's q in a station context, free bodies' quaternions normalised (a simulation drifts
    from unit length by ~1e-9, and InverseKinematics' unit-quaternion constraint would then be infeasible
    with those coordinates held fixed)."""
    plant = station.plant
    q = plant.GetPositions(station.plant_context(context)).copy()
    for index in plant.GetFloatingBaseBodies():
        start = plant.get_body(index).floating_positions_start()
        q[start:start + 4] /= np.linalg.norm(q[start:start + 4])
    return q


def _drop_plant_welds(ik: InverseKinematics) -> None:
    """InverseKinematics imposes the plant's weld constraints (a holder's grip on its object) whatever their
    active status; they belong to the simulation, and with the scene held fixed they only make the program
    infeasible (the weld sags microns in simulation)."""
    for binding in ik.prog().GetAllConstraints():
        if binding.evaluator().get_description().startswith("Weld "):
            ik.prog().RemoveConstraint(binding)


def solve_arm_ik(planning: PlanningScene, q_plant: np.ndarray, arm: tuple[str, str], X_WG: RigidTransform,
                 options: IkOptions | None = None, q_seed: np.ndarray | None = None) -> IkResult:
    """Posture of robot ``arm[0]`` that puts ``arm[1]``'s tool frame G at ``X_WG``, moving only that arm.

    ``q_plant`` is the scene (the plant's q, :func:`plant_positions`: every other joint and body stays where it
    is there); the arm's entries of ``q_seed`` (posture vector, default: the posture in ``q_plant``) seed the
    first try, then up to ``options.restarts`` tries start from uniform samples within the joint limits
    (seeded). Joints without limits come back within half a turn of the seed.
    """
    return _solve(planning.arm(*arm), q_plant, X_WG, options or IkOptions(), q_seed)


def _solve(scene: ArmScene, q_plant: np.ndarray, X_WG: RigidTransform, options: IkOptions,
           q_seed: np.ndarray | None) -> IkResult:
    start = time.perf_counter()
    q_posture = q_plant[scene.posture_indices]
    distance = scene.shoulder_distance(q_plant, X_WG.translation())
    if distance > scene.reach + options.position_tolerance:
        return IkResult(False, q_posture, scene.arm, time.perf_counter() - start, 0,
                        f"{scene.arm} arm: target {distance:.2f} m from the shoulder, reach {scene.reach:.2f} m")
    ik = ArmIk(scene, q_plant, X_WG, options)
    seed_arm = q_plant[scene.arm_indices] if q_seed is None else np.asarray(q_seed)[scene.arm_in_posture]
    rng = np.random.default_rng(options.seed)
    low, high = np.maximum(scene.lower, -np.pi), np.minimum(scene.upper, np.pi)
    with scene.collisions(options.allow_contact):
        for attempt in range(1, options.restarts + 2):
            q_solution = ik.solve(seed_arm if attempt == 1 else rng.uniform(low, high))
            if q_solution is not None:
                q_solution[scene.arm_indices] = scene.nearest_equivalent(q_solution[scene.arm_indices], seed_arm)
                return IkResult(True, q_solution[scene.posture_indices], scene.arm, time.perf_counter() - start,
                                attempt)
    return IkResult(False, q_posture, scene.arm, time.perf_counter() - start, options.restarts + 1,
                    f"{scene.arm} arm: no solution in {options.restarts + 1} tries ({ik.last_failure})")


class ArmIk:
    """The IK of one tool pose for one arm, the rest of the plant fixed at ``q_plant``.

    :meth:`solve` first solves without the clearance constraint (cheap) and keeps the answer if it has the
    clearance; otherwise it solves again from there with Drake's MinimumDistanceLowerBoundConstraint. Every
    answer is checked: tolerances by forward kinematics, clearance by a distance query. ``lower``/``upper``
    (arm joints) narrow the joint limits, e.g. to bound a step from the previous posture.
    """

    def __init__(self, scene: ArmScene, q_plant: np.ndarray, X_WG: RigidTransform, options: IkOptions,
                 lower: np.ndarray | None = None, upper: np.ndarray | None = None):
        self._scene, self._q_plant, self._X_WG, self._options = scene, q_plant, X_WG, options
        self._lower = scene.lower if lower is None else lower
        self._upper = scene.upper if upper is None else upper
        self._free = self._program(with_clearance=False)
        self._clear: InverseKinematics | None = None
        self.last_failure = ""

    def _program(self, with_clearance: bool) -> InverseKinematics:
        scene, options, X_WG = self._scene, self._options, self._X_WG
        plant = scene.station.plant
        ik = InverseKinematics(plant, scene.plant_context, with_joint_limits=False)
        _drop_plant_welds(ik)
        q = ik.q()
        others = np.setdiff1d(np.arange(plant.num_positions()), scene.arm_indices)
        ik.prog().AddBoundingBoxConstraint(self._q_plant[others], self._q_plant[others], q[others])
        ik.prog().AddBoundingBoxConstraint(self._lower, self._upper, q[scene.arm_indices])
        # Solve within slightly tighter bounds than promised: the solver stops on the boundary, give or take
        # its constraint tolerance. The position box lies inside the tolerance ball.
        half_width = np.full(3, _TIGHTER * options.position_tolerance / np.sqrt(3))
        ik.AddPositionConstraint(scene.G, np.zeros(3), plant.world_frame(),
                                 X_WG.translation() - half_width, X_WG.translation() + half_width)
        angle = _TIGHTER * options.orientation_tolerance
        if options.orientation == "approach":
            ik.AddAngleBetweenVectorsConstraint(plant.world_frame(), X_WG.rotation().col(0), scene.G,
                                                [1.0, 0.0, 0.0], 0.0, angle)
        elif options.orientation == "approach_closing":
            ik.AddAngleBetweenVectorsConstraint(plant.world_frame(), X_WG.rotation().col(1), scene.G,
                                                [0.0, 1.0, 0.0], 0.0, angle)
            ik.AddAngleBetweenVectorsConstraint(plant.world_frame(), X_WG.rotation().col(0), scene.G,
                                                [1.0, 0.0, 0.0], 0.0, _TIGHTER * options.approach_tolerance)
        else:
            ik.AddOrientationConstraint(scene.G, RotationMatrix(), plant.world_frame(), X_WG.rotation(), angle)
        if with_clearance:
            ik.AddMinimumDistanceLowerBoundConstraint(options.min_distance)
        return ik

    def solve(self, q_arm_guess: np.ndarray) -> np.ndarray | None:
        """The plant's q at a solution from ``q_arm_guess``, or None (call inside ``scene.collisions``)."""
        q_plant = self._run(self._free, self._scene.with_arm(self._q_plant, q_arm_guess))
        if q_plant is None or self._clear_enough(q_plant):
            return q_plant
        if self._clear is None:
            self._clear = self._program(with_clearance=True)
        q_plant = self._run(self._clear, q_plant)
        return q_plant if q_plant is not None and self._clear_enough(q_plant) else None

    def _run(self, ik: InverseKinematics, guess: np.ndarray) -> np.ndarray | None:
        result = SnoptSolver().Solve(ik.prog(), guess, _SNOPT_OPTIONS)
        # An iterate cut short by the iteration limit may still be an answer: within the joint bounds, it is
        # judged below by forward kinematics and a distance query like any other.
        usable = result.is_success() or (
            result.get_solution_result() == SolutionResult.kIterationLimit
            and ik.prog().CheckSatisfied(ik.prog().bounding_box_constraints(), result.get_x_val(), 1e-9))
        if not usable:
            self.last_failure = f"SNOPT: {result.get_solution_result().name}"
            return None
        q_plant = result.GetSolution(ik.q())
        if not _meets_tolerances(self._scene, q_plant, self._X_WG, self._options):
            self.last_failure = "tolerances missed"
            return None
        return q_plant

    def _clear_enough(self, q_plant: np.ndarray) -> bool:
        if self._options.min_distance is None:
            return True
        distance, pair = self._scene.min_distance(q_plant, self._options.min_distance)
        if distance < self._options.min_distance - DISTANCE_SLACK:
            self.last_failure = f"{pair} {distance * 1e3:.1f} mm apart"
            return False
        return True


def _meets_tolerances(scene: ArmScene, q_plant: np.ndarray, X_WG: RigidTransform, options: IkOptions) -> bool:
    """Forward kinematics check of a solution."""
    X_WG_found = scene.X_WG(q_plant)
    position_error = np.linalg.norm(X_WG_found.translation() - X_WG.translation())
    R_found, R = X_WG_found.rotation(), X_WG.rotation()
    if options.orientation == "approach":
        angle = angle_between(R_found.col(0), R.col(0))
    elif options.orientation == "approach_closing":
        if angle_between(R_found.col(0), R.col(0)) > options.approach_tolerance:
            return False
        angle = angle_between(R_found.col(1), R.col(1))
    else:
        angle = (R_found.inverse() @ R).ToAngleAxis().angle()
    return position_error <= options.position_tolerance and angle <= options.orientation_tolerance


def solve_ik_any_arm(planning: PlanningScene, q_plant: np.ndarray, robot: str, X_WG_by_arm: dict[str, RigidTransform],
                     options: IkOptions | None = None, preferred: str | None = None,
                     q_seed: np.ndarray | None = None) -> IkResult:
    """IK for whichever arm of ``robot`` reaches its target in ``X_WG_by_arm`` (arm -> tool pose).

    Arms are tried in turn: first those whose target lies within their reach (shoulder distance below the
    arm's length), ``preferred`` first among them, then the nearer; the next arm is tried when one fails.
    The result sums the tries' times and attempts; on failure its reason lists every arm's. ``q_seed`` is
    as in :func:`solve_arm_ik`.
    """
    options = options or IkOptions()

    def key(arm: str) -> tuple[bool, bool, float]:
        scene = planning.arm(robot, arm)
        distance = scene.shoulder_distance(q_plant, X_WG_by_arm[arm].translation())
        return distance > scene.reach, arm != preferred, distance

    elapsed, attempts, reasons = 0.0, 0, []
    for arm in sorted(X_WG_by_arm, key=key):
        result = _solve(planning.arm(robot, arm), q_plant, X_WG_by_arm[arm], options, q_seed)
        elapsed += result.solve_time_s
        attempts += result.attempts
        if result.success:
            result.solve_time_s, result.attempts = elapsed, attempts
            return result
        reasons.append(result.reason)
    return IkResult(False, q_plant[posture_indices(planning.station, robot)], "", elapsed, attempts, "; ".join(reasons))
