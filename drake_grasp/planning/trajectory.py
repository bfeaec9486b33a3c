"""Arm trajectories over a robot's posture vector: collision-free joint-space motions
(KinematicTrajectoryOptimization, SNOPT), straight-line tool motions (a chain of IK solves).

Like :mod:`drake_grasp.planning.ik`, the planners take the scene as the plant's positions ``q_plant`` and work
in a :class:`~drake_grasp.planning.scene.PlanningScene`'s planning context; only the chosen arm moves, every other posture joint stays at ``q_start``.
Every trajectory is checked afterwards along its whole path, not only where it was optimised: distance queries
over the arm's pairs, spaced by conservative advancement on a grid of ``CHECK_STEP`` of joint-space path.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from pydrake.math import BsplineBasis, RigidTransform
from pydrake.multibody.inverse_kinematics import MinimumDistanceLowerBoundConstraint
from pydrake.multibody.tree import Body
from pydrake.planning import KinematicTrajectoryOptimization
from pydrake.solvers import MathematicalProgram, MathematicalProgramResult, SnoptSolver, SolutionResult, SolverOptions
from pydrake.trajectories import BsplineTrajectory, PiecewisePolynomial, Trajectory

from drake_grasp.planning.ik import (
    DISTANCE_SLACK,
    ArmIk,
    ArmScene,
    ArmsScene,
    CollisionOptions,
    IkOptions,
    MovingScene,
    posture_indices,
)

if TYPE_CHECKING:
    from drake_grasp.planning.scene import PlanningScene

CHECK_STEP = 0.01  # rad of joint-space path (Euclidean) between two dense-check samples
MIN_CHECK_SAMPLES = 200
REPORTED_DISTANCE = 0.1  # m: a dense check reports clearances up to this (inf beyond)
_MIN_DURATION = 0.1  # s
_RETIME_MARGIN = 1.02  # a spline slowed to its sampled peak speed, and a little more for the peak between samples
# rad/s^2: the arm joints' largest planned acceleration, within what their effort limits give an extended arm.
# (Tracking is the station's inverse-dynamics feedforward's: without it the PD alone lagged a PR2 arm braking at
# 20 rad/s^2 by 10 mrad, a centimetre at the hand, more than the clearance kept; with it, by 0.6 mrad.)
ACCELERATION_LIMIT = 15.0
# A clear path matters, not the last digit of its cost: at SNOPT's default optimality tolerance (1e-6) the
# clearance-constrained stage can run for tens of seconds; at 1e-3 it takes a fraction of one.
_KTO_OPTIONS = SolverOptions()
_KTO_OPTIONS.SetOption(SnoptSolver.id(), "Major optimality tolerance", 1e-3)
_KTO_OPTIONS.SetOption(SnoptSolver.id(), "Major iterations limit", 200)


@dataclass
class TrajectoryOptions(CollisionOptions):
    velocity_scale: float = 1.0  # of the joints' velocity limits (the SDF's)
    acceleration_limit: float = ACCELERATION_LIMIT  # rad/s^2 for every arm joint
    num_control_points: int = 10
    collision_samples: int = 25  # path parameters s at which the second stage constrains the clearance
    # The second stage asks for min_distance + margin at its samples, so that the path between them keeps
    # min_distance (thin links such as finger pads pass a column between two samples otherwise).
    margin: float = 0.01  # m
    refinements: int = 2  # solves again with the clearance also constrained where a dense check failed
    max_duration: float = 20.0  # s


@dataclass
class ToolMotionOptions:
    ik: IkOptions = field(default_factory=lambda: IkOptions(restarts=0))  # each step's IK (restarts unused)
    tool_speed: float = 0.05  # m/s along the line
    tool_angular_speed: float = 0.5  # rad/s about the rotation axis
    max_joint_step: float = 0.2  # rad: a joint's largest change from one step to the next
    velocity_scale: float = 1.0  # of the joints' velocity limits
    acceleration_limit: float = ACCELERATION_LIMIT  # rad/s^2 for every arm joint


@dataclass
class TrajectoryResult:
    success: bool
    trajectory: Trajectory | None  # posture vector over t in [0, duration]
    duration: float
    solve_time_s: float
    min_distance: float  # smallest clearance of the arm at the dense samples (inf: none within REPORTED_DISTANCE)
    reason: str = ""  # why it failed
    method: str = ""  # "direct" (straight joint-space line), "kto" (trajectory optimization) or "cartesian"


def _start_positions(scene: ArmScene, q_plant: np.ndarray, q_start: np.ndarray) -> np.ndarray:
    q_plant = np.array(q_plant, dtype=float)
    q_plant[scene.posture_indices] = q_start
    return q_plant


def _posture_path(scene: ArmScene, q_start: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """Arm joint values -> posture vector, the other joints at ``q_start``."""
    def embed(q_arm: np.ndarray) -> np.ndarray:
        q = np.array(q_start, dtype=float)
        q[scene.arm_in_posture] = np.ravel(q_arm)
        return q
    return embed


def _dense_check(scene: MovingScene, q_plant: np.ndarray, trajectory: Trajectory, keep: float, *,
                 stop_short: bool = False, carry: Callable[[np.ndarray], np.ndarray] | None = None
                 ) -> tuple[float, str, np.ndarray]:
    """Smallest clearance along a posture trajectory (inside ``scene.collisions``), the pair, and the sample
    times with their clearances (rows ``[t, distance]``).

    Conservative advancement over a fine grid (every ``CHECK_STEP`` of joint-space path, at least
    ``MIN_CHECK_SAMPLES`` points): from a sample with clearance d the next one is the farthest grid point that
    no arm point can reach by moving more than d - ``keep`` (``scene.sweep_radii`` bounds the motion), so a
    result of at least ``keep`` holds along the whole path, not only at the samples. Below ``keep`` every grid
    point is checked; with ``stop_short``, the check ends at the first sample below ``keep`` (when a pass or
    fail is all the caller needs). ``carry`` (plant q -> plant q) moves what the arms carry with them at each
    sample; the sweep bound does not cover it, so then every grid point is checked."""
    times = np.linspace(trajectory.start_time(), trajectory.end_time(), MIN_CHECK_SAMPLES)
    q_arm = trajectory.vector_values(times)[scene.arm_in_posture]
    length = np.linalg.norm(np.diff(q_arm, axis=1), axis=0).sum()
    if length / (len(times) - 1) > CHECK_STEP:
        times = np.linspace(trajectory.start_time(), trajectory.end_time(), int(np.ceil(length / CHECK_STEP)) + 1)
        q_arm = trajectory.vector_values(times)[scene.arm_in_posture]
    swept = np.concatenate([[0.0], np.cumsum(scene.sweep_radii @ np.abs(np.diff(q_arm, axis=1)))])
    closest, closest_pair, samples, k = np.inf, "", [], 0
    while True:
        q_sample = scene.with_arm(q_plant, q_arm[:, k])
        distance, pair = scene.min_distance(q_sample if carry is None else carry(q_sample), REPORTED_DISTANCE)
        samples.append((times[k], distance))
        if distance < closest:
            closest, closest_pair = distance, pair
        if k == len(times) - 1 or (stop_short and distance < keep):
            return closest, closest_pair, np.array(samples)
        budget = min(distance, REPORTED_DISTANCE) - keep
        k = max(k + 1, int(np.searchsorted(swept, swept[k] + budget, side="right")) - 1) if (
            budget > 0 and carry is None) else k + 1


def _result(start: float, trajectory: Trajectory | None, min_distance: float, method: str,
            reason: str = "") -> TrajectoryResult:
    duration = trajectory.end_time() - trajectory.start_time() if trajectory is not None else 0.0
    return TrajectoryResult(not reason, trajectory if not reason else None, duration,
                            time.perf_counter() - start, min_distance, reason, method)


def plan_collision_free(planning: PlanningScene, q_plant: np.ndarray, robot: str, arm: str, q_start: np.ndarray,
                        q_goal: np.ndarray, options: TrajectoryOptions | None = None,
                        via: Callable[[], list[np.ndarray]] | None = None) -> TrajectoryResult:
    """A collision-free trajectory of ``robot``'s ``arm`` from posture ``q_start`` to ``q_goal``, at rest at both.

    The straight joint-space line when it is clear (``method="direct"``); otherwise Drake's two-stage
    KinematicTrajectoryOptimization over the arm's joints (position and velocity limits, duration and
    path-length costs; first without, then with the clearance constrained at ``collision_samples`` path
    parameters, seeded from the first), refined where the dense check finds the clearance short.
    ``q_goal`` may differ from ``q_start`` only in the arm's joints. ``via``, called only when the straight
    line is not clear, gives postures to pass through: first the C2 spline through them (``method="via"``),
    then the second stage from the polyline through them instead of the first stage's answer (the straight
    line may run through an obstacle too deep for the clearance gradients to push it out, e.g. the gripper
    through the object), then as above.
    """
    start = time.perf_counter()
    options = options or TrajectoryOptions()
    scene = planning.arm(robot, arm)
    q_start, q_goal = np.asarray(q_start, dtype=float), np.asarray(q_goal, dtype=float)
    others = np.setdiff1d(np.arange(len(q_start)), scene.arm_in_posture)
    if not np.allclose(q_start[others], q_goal[others]):
        raise ValueError(f"q_goal differs from q_start outside the {arm} arm's joints")
    q_plant = _start_positions(scene, q_plant, q_start)
    q0, q1 = q_start[scene.arm_in_posture], q_goal[scene.arm_in_posture]
    v_max = options.velocity_scale * scene.velocity_limit
    with scene.collisions(options.allow_contact):
        for name, q_arm in [("start", q0), ("goal", q1)]:
            distance, pair = scene.min_distance(scene.with_arm(q_plant, q_arm), REPORTED_DISTANCE)
            if options.min_distance is not None and distance < options.min_distance - DISTANCE_SLACK:
                return _result(start, None, distance, "", f"{name} in collision: {pair} {distance * 1e3:.1f} mm")
        # A cubic s(t) at rest at both ends peaks at 1.5 times the mean speed and at 6 dq / T^2 acceleration.
        duration = max(_MIN_DURATION, 1.5 * float(np.max(np.abs(q1 - q0) / v_max)),
                       float(np.sqrt(6.0 * np.max(np.abs(q1 - q0)) / options.acceleration_limit)))
        direct = PiecewisePolynomial.CubicHermite(
            [0.0, duration], np.column_stack([q_start, q_goal]), np.zeros((len(q_start), 2)))
        keep = (options.min_distance or 0.0) - DISTANCE_SLACK
        distance, pair, _ = _dense_check(scene, q_plant, direct, keep, stop_short=options.min_distance is not None)
        if options.min_distance is None or distance >= options.min_distance - DISTANCE_SLACK:
            return _result(start, direct, distance, "direct")
        waypoints = [np.asarray(q, dtype=float)[scene.arm_in_posture] for q in (via() if via else [])]
        if waypoints:
            through = _spline_through(scene, q_start, [q0, *waypoints, q1], v_max, options.acceleration_limit)
            distance_via, _, _ = _dense_check(scene, q_plant, through, keep, stop_short=True)
            if distance_via >= keep:
                return _result(start, through, distance_via, "via")
        result = _optimize(scene, q_plant, q_start, q0, q1, duration, v_max, options, start, keep, waypoints)
        if waypoints and not result.success:
            result = _optimize(scene, q_plant, q_start, q0, q1, duration, v_max, options, start, keep, [])
        if not result.success:
            result.reason += f" (the straight path first passes {pair} at {distance * 1e3:.1f} mm)"
        return result


def _spline_through(scene: ArmScene, q_start: np.ndarray, q_arm: list[np.ndarray], v_max: np.ndarray,
                    a_max: float) -> PiecewisePolynomial:
    """The C2 cubic posture spline through arm postures ``q_arm`` (the other joints at ``q_start``), at rest at
    both ends, timed within ``v_max`` and ``a_max``."""
    embed = _posture_path(scene, q_start)
    legs = [max(_MIN_DURATION, 1.5 * float(np.max(np.abs(b - a) / v_max))) for a, b in itertools.pairwise(q_arm)]
    return _timed_spline(scene, np.column_stack([embed(q) for q in q_arm]),
                         np.concatenate([[0.0], np.cumsum(legs)]), v_max, a_max)


def _slowdown(scene: ArmScene, trajectory: Trajectory, v_max: np.ndarray, a_max: float) -> float:
    """The factor by which ``trajectory``'s duration must grow for the arm's joints to stay within ``v_max`` and
    ``a_max`` (velocities scale as 1 / factor, accelerations as 1 / factor^2), 1 when they do."""
    times = np.linspace(trajectory.start_time(), trajectory.end_time(), MIN_CHECK_SAMPLES)
    rows = scene.arm_in_posture
    velocity = trajectory.MakeDerivative(1)
    speed = float(np.max(np.abs(velocity.vector_values(times)[rows]) / v_max[:, np.newaxis]))
    acceleration = float(np.max(np.abs(velocity.MakeDerivative(1).vector_values(times)[rows]))) / a_max
    factor = max(speed, np.sqrt(acceleration))
    return 1.0 if factor <= 1.0 else factor * _RETIME_MARGIN


def _timed_spline(scene: ArmScene, samples: np.ndarray, times: np.ndarray, v_max: np.ndarray,
                  a_max: float = ACCELERATION_LIMIT) -> PiecewisePolynomial:
    """The C2 cubic spline through posture ``samples`` at knot ``times``, at rest at both ends; the same path
    slowed down where the arm's joints would pass ``v_max`` or ``a_max``."""
    zero = np.zeros(samples.shape[0])
    spline = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(times, samples, zero, zero)
    factor = _slowdown(scene, spline, v_max, a_max)
    return spline if factor == 1.0 else PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        times * factor, samples, zero, zero)


def _slowed_bspline(scene: ArmScene, trajectory: BsplineTrajectory, v_max: np.ndarray, a_max: float
                    ) -> BsplineTrajectory:
    """The same B-spline path with its knots stretched so the arm stays within ``v_max`` and ``a_max``."""
    factor = _slowdown(scene, trajectory, v_max, a_max)
    if factor == 1.0:
        return trajectory
    basis = trajectory.basis()
    return BsplineTrajectory(BsplineBasis(basis.order(), [k * factor for k in basis.knots()]),
                             trajectory.control_points())


def _optimize(scene: ArmScene, q_plant: np.ndarray, q_start: np.ndarray, q0: np.ndarray, q1: np.ndarray,
              duration: float, v_max: np.ndarray, options: TrajectoryOptions, start: float, keep: float,
              via: list[np.ndarray]) -> TrajectoryResult:
    n = len(q0)
    trajopt = KinematicTrajectoryOptimization(n, options.num_control_points, 4, duration)
    prog = trajopt.get_mutable_prog()
    trajopt.AddDurationCost(1.0)
    trajopt.AddPathLengthCost(1.0)
    # Limits widened to the end points: a measured start may lie a hair beyond a limit.
    trajopt.AddPositionBounds(np.minimum(scene.lower, np.minimum(q0, q1)), np.maximum(scene.upper, np.maximum(q0, q1)))
    trajopt.AddVelocityBounds(-v_max, v_max)
    trajopt.AddDurationConstraint(_MIN_DURATION, options.max_duration)
    for s, q in [(0.0, q0), (1.0, q1)]:
        trajopt.AddPathPositionConstraint(q, q, s)
        trajopt.AddPathVelocityConstraint(np.zeros(n), np.zeros(n), s)
    corners = np.array([q0, *via, q1])
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(corners, axis=0), axis=1))])
    line = [np.array([np.interp(s, along, corners[:, j]) for j in range(n)])
            for s in np.linspace(0.0, along[-1], options.num_control_points)]
    trajopt.SetInitialGuess(BsplineTrajectory(trajopt.basis(), [q[:, np.newaxis] for q in line]))
    solver = SnoptSolver()
    if not via:
        result = solver.Solve(prog, None, _KTO_OPTIONS)
        if not result.is_success():
            return _result(start, None, np.nan, "kto", f"stage 1: SNOPT {result.get_solution_result().name}")
        prog.SetInitialGuessForAllVariables(result.get_x_val())
    clearance = MinimumDistanceLowerBoundConstraint(
        scene.station.plant, options.min_distance + options.margin, scene.plant_context, None, 0.01)
    path_parameters = np.linspace(0.0, 1.0, options.collision_samples)[1:-1]
    embed = _posture_path(scene, q_start)
    for _ in range(options.refinements + 1):
        control_points = prog.GetInitialGuess(trajopt.control_points())
        for s in path_parameters:
            _add_path_clearance(prog, trajopt, clearance, scene, q_plant, s, control_points)
        result = solver.Solve(prog, None, _KTO_OPTIONS)
        if not _usable(prog, result):
            return _result(start, None, np.nan, "kto", f"stage 2: SNOPT {result.get_solution_result().name}")
        prog.SetInitialGuessForAllVariables(result.get_x_val())
        arm_trajectory = trajopt.ReconstructTrajectory(result)
        trajectory = BsplineTrajectory(arm_trajectory.basis(),
                                       [embed(c)[:, np.newaxis] for c in arm_trajectory.control_points()])
        distance, pair, samples = _dense_check(scene, q_plant, trajectory, keep)
        if distance >= keep:
            return _result(start, _slowed_bspline(scene, trajectory, v_max, options.acceleration_limit), distance,
                           "kto")
        path_parameters = _worst_of_each_run(samples, keep) / trajectory.end_time()
    return _result(start, None, distance, "kto",
                   f"clearance short after {options.refinements} refinements: {pair} {distance * 1e3:.1f} mm")


def _usable(prog: MathematicalProgram, result: MathematicalProgramResult) -> bool:
    """SNOPT's answer, or its last iterate when it ran out of iterations but meets every linear constraint
    (limits, end points, duration): the dense check then judges the clearance."""
    if result.is_success():
        return True
    linear = [*prog.bounding_box_constraints(), *prog.linear_constraints(), *prog.linear_equality_constraints()]
    return (result.get_solution_result() == SolutionResult.kIterationLimit
            and prog.CheckSatisfied(linear, result.get_x_val(), 1e-6))


def _worst_of_each_run(samples: np.ndarray, bound: float) -> np.ndarray:
    """The time of the smallest clearance in each run of consecutive samples (rows ``[t, distance]``) below
    ``bound``."""
    short = samples[:, 1] < bound
    runs = np.split(np.arange(len(samples)), np.flatnonzero(np.diff(short)) + 1)
    return np.array([samples[run[np.argmin(samples[run, 1])], 0] for run in runs if short[run[0]]])


def _add_path_clearance(prog: MathematicalProgram, trajopt: KinematicTrajectoryOptimization,
                        clearance: MinimumDistanceLowerBoundConstraint, scene: ArmScene, q_plant: np.ndarray,
                        s: float, x_guess: np.ndarray) -> None:
    """Constrain the clearance at path parameter ``s``. The constraint takes the plant's whole q: new variables
    q_s, the arm's tied to r(s) (a combination of the active control points), the others fixed at
    ``q_plant``; their initial guess follows ``x_guess`` (the control points' values)."""
    basis: BsplineBasis = trajopt.basis()
    active = basis.ComputeActiveBasisFunctionIndices(s)
    weights = np.array([basis.EvaluateBasisFunctionI(i, s) for i in active])
    control_points = trajopt.control_points()
    q_s = prog.NewContinuousVariables(len(q_plant), f"q_s{s:.3f}")
    others = np.setdiff1d(np.arange(len(q_plant)), scene.arm_indices)
    prog.AddBoundingBoxConstraint(q_plant[others], q_plant[others], q_s[others])
    for row, index in enumerate(scene.arm_indices):
        prog.AddLinearEqualityConstraint(np.concatenate([[1.0], -weights])[np.newaxis, :], [0.0],
                                         np.concatenate([[q_s[index]], control_points[row, active]]))
    prog.AddConstraint(clearance, q_s)
    prog.SetInitialGuess(q_s, scene.with_arm(q_plant, x_guess[:, active] @ weights))


def straight_line_tool_motion(planning: PlanningScene, q_plant: np.ndarray, robot: str, arm: str, q_start: np.ndarray,
                              X_WG_end: RigidTransform, steps: int,
                              options: ToolMotionOptions | None = None) -> TrajectoryResult:
    """Move the tool frame G along the straight line (and the shortest rotation) from its pose at ``q_start``
    to ``X_WG_end``, at rest at both ends: the final approach to a grasp, or the lift after closing.

    ``steps`` IK solves at evenly spaced poses, each seeded from the previous and within ``max_joint_step``
    of it, joined by a C2 cubic spline timed by the tool speeds (slowed to the joint velocity limits).
    """
    start = time.perf_counter()
    options = options or ToolMotionOptions()
    scene = planning.arm(robot, arm)
    q_start = np.asarray(q_start, dtype=float)
    q_plant = _start_positions(scene, q_plant, q_start)
    X_WG_start = scene.X_WG(q_plant)
    Q_start, Q_end = X_WG_start.rotation().ToQuaternion(), X_WG_end.rotation().ToQuaternion()
    q_arm = [q_start[scene.arm_in_posture]]
    with scene.collisions(options.ik.allow_contact):
        for k in range(1, steps + 1):
            fraction = k / steps
            X_WG = RigidTransform(Q_start.slerp(fraction, Q_end),
                                  (1 - fraction) * X_WG_start.translation() + fraction * X_WG_end.translation())
            ik = ArmIk(scene, q_plant, X_WG, options.ik, np.maximum(scene.lower, q_arm[-1] - options.max_joint_step),
                       np.minimum(scene.upper, q_arm[-1] + options.max_joint_step))
            q_solution = ik.solve(q_arm[-1])
            if q_solution is None:
                return _result(start, None, np.nan, "cartesian", f"step {k}/{steps}: {ik.last_failure}")
            q_arm.append(q_solution[scene.arm_indices])
        length = np.linalg.norm(X_WG_end.translation() - X_WG_start.translation())
        angle = (X_WG_start.rotation().inverse() @ X_WG_end.rotation()).ToAngleAxis().angle()
        duration = max(_MIN_DURATION, length / options.tool_speed, angle / options.tool_angular_speed)
        embed = _posture_path(scene, q_start)
        trajectory = _timed_spline(scene, np.column_stack([embed(q) for q in q_arm]),
                                   np.linspace(0.0, duration, steps + 1), options.velocity_scale * scene.velocity_limit,
                                   options.acceleration_limit)
        keep = (options.ik.min_distance or 0.0) - DISTANCE_SLACK
        distance, pair, _ = _dense_check(scene, q_plant, trajectory, keep,
                                         stop_short=options.ik.min_distance is not None)
    if options.ik.min_distance is not None and distance < keep:
        return _result(start, None, distance, "cartesian", f"between steps: {pair} {distance * 1e3:.1f} mm")
    return _result(start, trajectory, distance, "cartesian")


def check_arms_trajectory(planning: PlanningScene, q_plant: np.ndarray, robot: str, arms: list[str], trajectory: Trajectory,
                          min_distance: float, allow_contact: tuple[str, ...] = (), *, stop_short: bool = False,
                          carried: Sequence[tuple[str, Body, RigidTransform]] = ()) -> tuple[float, str]:
    """Smallest clearance of ``robot``'s ``arms`` moving together along posture ``trajectory`` (their links
    against everything else and against each other), checked along the whole path, and the closest pair
    (``stop_short``: once one is below ``min_distance``, that clearance and its pair). ``carried``: (arm, free
    body, X_GB) of each object an arm holds, moved with its tool frame G."""
    scene = ArmsScene([planning.arm(robot, arm) for arm in arms])
    q_plant = np.array(q_plant, dtype=float)
    q_plant[posture_indices(planning.station, robot)] = trajectory.value(trajectory.start_time()).ravel()

    def carry(q: np.ndarray) -> np.ndarray:
        for arm, body, X_GB in carried:
            X_WB = planning.arm(robot, arm).X_WG(q) @ X_GB
            start = body.floating_positions_start()
            q[start:start + 7] = np.concatenate([X_WB.rotation().ToQuaternion().wxyz(), X_WB.translation()])
        return q

    with scene.collisions(allow_contact):
        distance, pair, _ = _dense_check(scene, q_plant, trajectory, min_distance - DISTANCE_SLACK,
                                         stop_short=stop_short, carry=carry if carried else None)
    return distance, pair
