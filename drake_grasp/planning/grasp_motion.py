"""The grasp motion every pipeline shares, for any robot: path to the pre-grasp, straight approach, close,
straight lift (optionally checked: something between the fingers), and optionally a carry to a place pose where
the gripper opens, and the way home again.

It plans in a :class:`~drake_grasp.planning.scene.PlanningScene`, the world given as the plant's positions
``q_plant``, for one arm of one robot; the gripper's opening comes from its
finger joints' limits. The trajectories are posture vectors over time from 0, as
:class:`~drake_grasp.planning.planner.GraspPlan` carries them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from pydrake.math import RigidTransform
from pydrake.trajectories import PiecewisePolynomial, Trajectory

from drake_grasp.grasping.targets import GraspTarget, PlanFailure
from drake_grasp.grasping.transforms import pregrasp_pose
from drake_grasp.planning.ik import IkOptions, solve_arm_ik
from drake_grasp.planning.planner import GraspPlan
from drake_grasp.planning.trajectory import (
    ToolMotionOptions,
    TrajectoryOptions,
    TrajectoryResult,
    plan_collision_free,
    straight_line_tool_motion,
)
from drake_grasp.planning.world import swept_clearance
from drake_grasp.scenarios.station import Station

if TYPE_CHECKING:
    from drake_grasp.planning.scene import PlanningScene

# Ways out of a holder (unit vectors, world frame): the eight horizontal headings, down, and down at 45 deg along
# each heading; up is the lift's own way.
WITHDRAW_DIRECTIONS = tuple(
    np.array(d) / np.linalg.norm(d) for d in
    [(np.cos(a), np.sin(a), z) for z in (0.0, -1.0) for a in np.radians(np.arange(0, 360, 45))] + [(0.0, 0.0, -1.0)])
OPENING_MARGIN = 0.005  # m short of the fingers' joint limits: the open gripper does not ride its end stops


@dataclass
class GraspMotionOptions:
    """How the shared grasp motion moves."""

    pregrasp_distance: float = 0.10  # m behind the grasp along the approach
    retreat: float = 0.15  # m further back: a via posture for a way in that would cross the object
    lift_height: float = 0.10  # m, straight up after closing
    steps: int = 6  # IK solves along each straight tool motion
    tool_speed: float = 0.2  # m/s along the approach and the lift
    # The last centimetres pass close to a holder (a hand, a clamp): 2 mm of clearance, not the path's 5.
    approach_clearance: float = 0.002
    path: TrajectoryOptions = field(default_factory=TrajectoryOptions)
    ik_orientation: str = "full"  # IkOptions.orientation for the approach and lift ("approach_closing": 5-DOF)
    release_hold: bool = False  # a holder presents the object and lets go once the gripper has closed
    X_WG_place: RigidTransform | None = None  # carry the object here after the lift and open the gripper
    carry_steps: int = 12  # IK solves along the carry, at the lift's height, to above the place
    # m past the gripper's closed limit its fingers must stay apart after the lift for the grasp to count as held
    # (None: no check)
    hold_margin: float | None = None
    # A held object's ways out of its holder before the lift (see withdrawals): the distances (m) each way
    # goes, how many of the best are planned before lifting straight up, and the clearance (m) they rank by.
    withdraw_distances: tuple[float, ...] = (0.06, 0.10)
    withdraw_tries: int = 6
    withdraw_margin: float = 0.02
    return_home: bool = False  # after the place, a collision-free path back to the posture the plan started from


def gripper_opening(station: Station, robot: str, gripper: str, margin: float = OPENING_MARGIN) -> float:
    """The widest opening of ``robot``'s ``gripper`` (opening = q_r - q_l, its finger joints' limits), less
    ``margin``."""
    plant = station.plant
    model = plant.GetModelInstanceByName(station.scenario.robots[robot].model)
    left, right = (plant.GetJointByName(j, model) for j in station.scenario.robots[robot].grippers[gripper].joints)
    # Rounded to the micrometre: the limits' difference carries float noise that a commanded width passes on.
    return round(float(right.position_upper_limits()[0] - left.position_lower_limits()[0]) - margin, 6)


def gripper_closed(station: Station, robot: str, gripper: str) -> float:
    """The narrowest opening of ``robot``'s ``gripper`` (its finger joints' limits): where it closes on nothing."""
    plant = station.plant
    model = plant.GetModelInstanceByName(station.scenario.robots[robot].model)
    left, right = (plant.GetJointByName(j, model) for j in station.scenario.robots[robot].grippers[gripper].joints)
    return round(float(right.position_lower_limits()[0] - left.position_upper_limits()[0]), 6)


def plan_grasp_motion(planning: PlanningScene, q_plant: np.ndarray, robot: str, target: GraspTarget, q_now: np.ndarray,
                      q_pregrasp: np.ndarray, options: GraspMotionOptions) -> GraspPlan | PlanFailure:
    """Path from ``q_now`` to the pre-grasp posture ``q_pregrasp``, straight approach to ``target.X_WG`` and lift,
    for ``target.arm`` of ``robot`` in ``planning``, the world at ``q_plant``."""
    arm, X_WG = target.arm, target.X_WG
    station = planning.station

    def via() -> list[np.ndarray]:
        """When the way in is blocked (often by the object itself): pass a posture further back along the
        approach axis."""
        back = solve_arm_ik(planning, q_plant, (robot, arm),
                            pregrasp_pose(X_WG, options.pregrasp_distance + options.retreat),
                            IkOptions(restarts=2, orientation=options.ik_orientation), q_seed=q_pregrasp)
        return [back.q] if back.success else []

    to_pregrasp = plan_collision_free(planning, q_plant, robot, arm, q_now, q_pregrasp, options.path, via=via)
    if not to_pregrasp.success:
        return PlanFailure("planning_failed", to_pregrasp.reason, {"arm": arm})
    motion = ToolMotionOptions(ik=IkOptions(restarts=0, min_distance=options.approach_clearance,
                                            allow_contact=(target.object,), orientation=options.ik_orientation),
                               tool_speed=options.tool_speed)
    approach = straight_line_tool_motion(planning, q_plant, robot, arm, q_pregrasp, X_WG, options.steps, motion)
    if not approach.success:
        return PlanFailure("unreachable", f"approach: {approach.reason}", {"arm": arm})
    q_grasp = approach.trajectory.value(approach.trajectory.end_time()).ravel()
    lift = _lift(planning, q_plant, robot, target, q_grasp, options, motion)
    if isinstance(lift, PlanFailure):
        return lift
    place = None
    places = target.X_WG_places or (() if options.X_WG_place is None else (options.X_WG_place,))
    if places:
        q_lifted = lift.trajectory.value(lift.trajectory.end_time()).ravel()
        carries = (_carry(planning, q_plant, robot, arm, q_lifted, X_WG_place, options, motion) for X_WG_place in places)
        failures = []
        for carry in carries:
            if not isinstance(carry, PlanFailure):
                place = carry
                break
            failures.append(carry)
        else:
            more = f" ({len(failures) - 1} other place poses failed too)" if len(failures) > 1 else ""
            return PlanFailure(failures[0].outcome, failures[0].reason + more, failures[0].info)
    to_home = None
    if place is not None and options.return_home:
        home = plan_collision_free(planning, q_plant, robot, arm, place.value(place.end_time()).ravel(), q_now,
                                   options.path)
        if not home.success:
            return PlanFailure("planning_failed", f"home again: {home.reason}", {"arm": arm})
        to_home = home.trajectory
    gripper = station.scenario.robots[robot].arms[arm].gripper
    widest = gripper_opening(station, robot, gripper)
    open_width = widest if target.open_width is None else min(widest, target.open_width)
    hold_check = None if options.hold_margin is None else gripper_closed(station, robot, gripper) + options.hold_margin
    return GraspPlan((gripper,), to_pregrasp.trajectory, approach.trajectory, lift.trajectory,
                     open_width, target.close_width, place=place, release_hold=options.release_hold,
                     info={"arm": arm, "X_WG": X_WG}, hold_check=hold_check, to_home=to_home)


def _lift(planning: PlanningScene, q_plant: np.ndarray, robot: str, target: GraspTarget, q_grasp: np.ndarray,
          options: GraspMotionOptions, motion: ToolMotionOptions) -> TrajectoryResult | PlanFailure:
    """The lift after closing: to ``options.lift_height`` above the grasp, first out of the holder where
    ``target.withdraw_W`` says something holds the object (:func:`withdrawals`: the ways out tried in turn;
    straight up from the grasp where none plans)."""
    arm, X_WG = target.arm, target.X_WG
    p_WG_up = X_WG.translation() + [0.0, 0.0, options.lift_height]
    for withdraw_W in withdrawals(planning, q_plant, target, options)[:options.withdraw_tries]:
        X_WG_out = RigidTransform(X_WG.rotation(), X_WG.translation() + withdraw_W)
        out = straight_line_tool_motion(planning, q_plant, robot, arm, q_grasp, X_WG_out, options.steps, motion)
        if out.success:
            q_out = out.trajectory.value(out.trajectory.end_time()).ravel()
            # Up to the lift's height above the grasp, whichever way the withdrawal went.
            lift = straight_line_tool_motion(planning, q_plant, robot, arm, q_out,
                                             RigidTransform(X_WG.rotation(), p_WG_up + [*withdraw_W[:2], 0.0]),
                                             options.steps, motion)
            if lift.success:
                lift.trajectory.shiftRight(out.trajectory.end_time())
                out.trajectory.ConcatenateInTime(lift.trajectory)
                return TrajectoryResult(True, out.trajectory, out.duration + lift.duration,
                                        out.solve_time_s + lift.solve_time_s, min(out.min_distance, lift.min_distance),
                                        method=out.method)
    lift = straight_line_tool_motion(planning, q_plant, robot, arm, q_grasp, RigidTransform(X_WG.rotation(), p_WG_up),
                                     options.steps, motion)
    if not lift.success:
        return PlanFailure("unreachable", f"lift: {lift.reason}", {"arm": arm})
    return lift


def withdrawals(planning: PlanningScene, q_plant: np.ndarray, target: GraspTarget, options: GraspMotionOptions
                ) -> list[np.ndarray]:
    """The ways (tool displacements, m, world frame) out of the holder before the lift, best first: along
    ``target.withdraw_W`` and the directions of WITHDRAW_DIRECTIONS within 90 deg of it, each by every one of
    ``options.withdraw_distances``, ranked by how far the carried object keeps from the world the planners see
    (:func:`~drake_grasp.planning.world.swept_clearance`) along the withdrawal and the lift after it: the mean
    shortfall from ``options.withdraw_margin``; ties in the order above. None (an empty list) without
    ``target.withdraw_W``."""
    if target.withdraw_W is None:
        return []
    away = target.withdraw_W / np.linalg.norm(target.withdraw_W)
    directions = sorted((d for d in WITHDRAW_DIRECTIONS if d @ away >= 0.0), key=lambda d: -(d @ away))
    candidates = [distance * d for d in (away, *directions) for distance in options.withdraw_distances]
    sweeps = [np.vstack([_samples(np.zeros(3), w), _samples(w, np.array([w[0], w[1], options.lift_height]))[1:]])
              for w in candidates]
    clearance = swept_clearance(planning, q_plant, target.object, sweeps, reach=options.withdraw_margin)
    shortfall = [float(np.mean(options.withdraw_margin - c)) for c in clearance]
    order = sorted(range(len(candidates)), key=lambda k: (round(shortfall[k], 4), k))
    return [candidates[k] for k in order]


def _samples(p_from: np.ndarray, p_to: np.ndarray, step: float = 0.02) -> np.ndarray:
    """Points (N x 3) from ``p_from`` to ``p_to``, both included, at most ``step`` (m) apart."""
    count = max(2, int(np.ceil(np.linalg.norm(p_to - p_from) / step)) + 1)
    return p_from + np.linspace(0.0, 1.0, count)[:, None] * (p_to - p_from)


def _carry(planning: PlanningScene, q_plant: np.ndarray, robot: str, arm: str, q_lifted: np.ndarray, X_WG_place: RigidTransform,
           options: GraspMotionOptions, motion: ToolMotionOptions) -> Trajectory | PlanFailure:
    """From the lift, straight across at the lift's height to above ``X_WG_place`` (where the arm cannot keep the
    tool on that line, a collision-free path in joint space to a posture above it), then straight down to it."""
    X_WG_above = RigidTransform(X_WG_place.rotation(), X_WG_place.translation() + [0.0, 0.0, options.lift_height])
    across = straight_line_tool_motion(planning, q_plant, robot, arm, q_lifted, X_WG_above, options.carry_steps, motion)
    if across.success:
        place = across.trajectory.Clone()
    else:
        # The posture above the place on the branch that reaches down to it: seeded from one at the place.
        ik = IkOptions(restarts=2, orientation=options.ik_orientation)
        at_place = solve_arm_ik(planning, q_plant, (robot, arm), X_WG_place, ik, q_seed=q_lifted)
        above = solve_arm_ik(planning, q_plant, (robot, arm), X_WG_above, ik,
                             q_seed=at_place.q if at_place.success else q_lifted)
        if not above.success:
            return PlanFailure("unreachable", f"carry: {across.reason}; above the place: {above.reason}", {"arm": arm})
        free = plan_collision_free(planning, q_plant, robot, arm, q_lifted, above.q, options.path)
        if not free.success:
            return PlanFailure("unreachable", f"carry: {across.reason}; in joint space: {free.reason}", {"arm": arm})
        place = _piecewise(free.trajectory)
    q_above = place.value(place.end_time()).ravel()
    down = straight_line_tool_motion(planning, q_plant, robot, arm, q_above, X_WG_place, options.steps, motion)
    if not down.success:
        return PlanFailure("unreachable", f"place: {down.reason}", {"arm": arm})
    lowering = down.trajectory.Clone()
    lowering.shiftRight(place.end_time())
    place.ConcatenateInTime(lowering)
    return place


def _piecewise(trajectory: Trajectory, samples: int = 40) -> PiecewisePolynomial:
    """A trajectory (e.g. trajectory optimisation's B-spline) as a cubic through ``samples`` of it, at rest at both
    ends, so that later segments can be concatenated in time."""
    times = np.linspace(trajectory.start_time(), trajectory.end_time(), samples)
    values = np.column_stack([trajectory.value(t).ravel() for t in times])
    zero = np.zeros((values.shape[0], 1))
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(times - times[0], values, zero, zero)
