"""The planning blocks as LeafSystems: IK, trajectory optimisation and the trajectory source.

In a trial's diagram they sit between the grasp transform and the robot::

    planner.request -> grasp_transform -> ik -> trajectory_optimization -> planner.plan
    planner.mode -> trajectory_source -> robot position / velocity commands

* :class:`IkSystem`: ``targets`` (:class:`GraspTargets`) and the ``request`` -> ``solutions``
  (:class:`IkSolutions`): Drake InverseKinematics of each alternative's pre-grasp, in order, the arm chosen by
  reach (the preferred arm first) with a fall-back to the other: per object the first MAX_CANDIDATES
  candidates, as many as the next block may try, each solved when that block first reads it.
* :class:`TrajectoryOptimizationSystem`: ``solutions`` -> ``plan`` (``GraspPlan | PlanFailure``): the shared
  grasp motion (:mod:`drake_grasp.planning.grasp_motion`) for each solution until one plans end to end; with
  several objects, each object's arm in turn (the arm planned first standing at its grasp, its pre-grasp or its
  lift's end), both orders,
  then the arms run together and checked against each other (:func:`run_together`: where their paths would
  cross, one arm waits for the other).
* :class:`TrajectorySource`: the planner's ``mode`` -> ``position_command``, ``velocity_command``: the plan's
  phase trajectories as the planner steps through them.

Each block's output is computed when its consumer evaluates it (once per plan: the planner asks in the update
in which every object is seen) and cached until its inputs change. The blocks plan in the rig's
:class:`~drake_grasp.planning.scene.PlanningScene`, given at construction; the world comes through the ports as
plain data (the plant's positions and the perceived world of :class:`GraspTargets`).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.tree import Body
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_grasp.grasping.targets import GraspTarget, GraspTargets, PlanFailure, PlanRequest
from drake_grasp.planning.grasp_motion import GraspMotionOptions, plan_grasp_motion
from drake_grasp.planning.ik import (
    DISTANCE_SLACK,
    IkOptions,
    IkResult,
    posture_indices,
    solve_arm_ik,
    solve_ik_any_arm,
)
from drake_grasp.planning.planner import GraspPlan, PlannerStatus, commanded_posture, commanded_velocity, merge_plans
from drake_grasp.planning.trajectory import check_arms_trajectory

if TYPE_CHECKING:
    from drake_grasp.planning.scene import PlanningScene

MAX_CANDIDATES = 6  # (alternative, arm) candidates of one object tried before the planner gives up
# m between the arms (and everything else) when several run together, per phase.
TOGETHER_CLEARANCE = {"to_pregrasp": 0.005, "approach": 0.002, "lift": 0.002}
# Where arms running a phase together would pass too close, one waits this many times the other's phase, the
# shortest wait that clears taken (1: until the other has finished).
WAIT_FRACTIONS = (0.25, 0.5, 0.75, 1.0, 1.5)
# Where no arm reaches a pre-grasp (a grasp near the body leaves the wrist no room behind it): one this fraction
# of the way from the grasp.
NEARER_PREGRASP = 0.5


@dataclass
class IkCandidate:
    """One IK answer for one alternative: ``ik.arm``'s pre-grasp posture for ``target`` (None when no arm of
    the alternative reached it)."""

    alternative: int
    target: GraspTarget | None
    ik: IkResult


def _nearer_pregrasp(target: GraspTarget) -> RigidTransform:
    """``target``'s pre-grasp moved towards its grasp, to NEARER_PREGRASP of the way."""
    p_WG, p_WP = target.X_WG.translation(), target.X_WG_pregrasp.translation()
    return RigidTransform(target.X_WG_pregrasp.rotation(), p_WG + NEARER_PREGRASP * (p_WP - p_WG))


class Candidates:
    """One object's IK candidates (at most MAX_CANDIDATES of ``found``), each solved when it is first read and
    kept: the trajectory optimisation stops at the first that plans, so the rest are never solved (the same
    answers, in the same order, as solving them all up front). Read again (another arm order), it solves
    nothing twice. A value: copying it shares what is solved and what is not yet."""

    def __init__(self, found: Iterator[IkCandidate]):
        self._found = itertools.islice(found, MAX_CANDIDATES)
        self._solved: list[IkCandidate] = []

    def __iter__(self) -> Iterator[IkCandidate]:
        k = 0
        while k < len(self._solved) or self._solve_next():
            yield self._solved[k]
            k += 1

    def _solve_next(self) -> bool:
        candidate = next(self._found, None)
        if candidate is not None:
            self._solved.append(candidate)
        return candidate is not None

    def __len__(self) -> int:
        return sum(1 for _ in self)

    def __bool__(self) -> bool:
        return bool(self._solved) or self._solve_next()

    def __deepcopy__(self, memo: dict) -> Candidates:
        return self


@dataclass
class IkSolutions:
    """The IK block's answers for a set of grasp targets: per object, its candidates in the order to try them."""

    targets: GraspTargets
    candidates: list[Candidates]


def ik_candidates(planning: PlanningScene, robot: str, targets: GraspTargets, index: int, q_seed: np.ndarray,
                  options: IkOptions, arms: tuple[str, ...] | None = None) -> Iterator[IkCandidate]:
    """Object ``index``'s candidates in the scene ``targets.q_plant``, in order: for each alternative, the arm
    that reaches its pre-grasp (``arms`` only; where none does, its pre-grasp NEARER_PREGRASP of the way from the
    grasp); then the same arm's pre-grasp worked back from a posture at the grasp itself (another IK branch,
    from which the straight approach can run), then the next arm; an alternative no arm reaches yields one
    failed candidate and the next alternative follows."""
    q_plant = targets.q_plant
    for k, alternative in enumerate(targets.objects[index]):
        remaining = {arm: t for arm, t in alternative.items() if arms is None or arm in arms}
        while remaining:
            first = next(iter(remaining.values()))
            allowed = replace(options, allow_contact=(first.object,))
            ik = solve_ik_any_arm(planning, q_plant, robot, {arm: t.X_WG_pregrasp for arm, t in remaining.items()},
                                  allowed, preferred=targets.preferred, q_seed=q_seed)
            if not ik.success:  # a pre-grasp too near the body: from nearer the grasp
                nearer = {arm: replace(t, X_WG_pregrasp=_nearer_pregrasp(t)) for arm, t in remaining.items()}
                again = solve_ik_any_arm(planning, q_plant, robot, {arm: t.X_WG_pregrasp for arm, t in nearer.items()},
                                         allowed, preferred=targets.preferred, q_seed=q_seed)
                if not again.success:
                    yield IkCandidate(k, None, ik)
                    break
                remaining, ik = nearer, again
            target = remaining.pop(ik.arm)
            yield IkCandidate(k, target, ik)
            at_grasp = solve_arm_ik(planning, q_plant, (robot, ik.arm), target.X_WG, allowed, q_seed)
            if at_grasp.success:
                back = solve_arm_ik(planning, q_plant, (robot, ik.arm), target.X_WG_pregrasp, allowed, at_grasp.q)
                if back.success and not np.allclose(back.q, ik.q, atol=1e-3):
                    yield IkCandidate(k, target, back)


class IkSystem(LeafSystem):
    """``targets`` and ``request`` -> ``solutions`` (:class:`IkSolutions`, or the transform's ``PlanFailure``
    passed on, or None with no request): each object's first MAX_CANDIDATES candidates (:func:`ik_candidates`),
    seeded from the measured posture, each solved as the next block reads it (:class:`Candidates`); with several
    objects, each by the arms of its targets."""

    def __init__(self, planning: PlanningScene, robot: str, options: IkOptions | None = None):
        super().__init__()
        self._planning, self._robot, self._options = planning, robot, options or IkOptions()
        self._targets = self.DeclareAbstractInputPort("targets", AbstractValue.Make(None))
        self._request = self.DeclareAbstractInputPort("request", AbstractValue.Make(None))
        self.DeclareAbstractOutputPort("solutions", lambda: AbstractValue.Make(None), self._calc)

    def solutions(self, targets: GraspTargets | PlanFailure | None, request: PlanRequest | None
                  ) -> IkSolutions | PlanFailure | None:
        if request is None or not isinstance(targets, GraspTargets):
            return None if request is None else targets
        self._planning.use_world(targets.world)
        several = len(targets.objects) > 1
        candidates = []
        for index, alternatives in enumerate(targets.objects):
            arms = tuple(next(iter(alternatives)).keys()) if several and alternatives else None
            found = ik_candidates(self._planning, self._robot, targets, index, request.q_posture, self._options, arms)
            candidates.append(Candidates(found))
        return IkSolutions(targets, candidates)

    def _calc(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self.solutions(self._targets.Eval(context), self._request.Eval(context)))


class TrajectoryOptimizationSystem(LeafSystem):
    """``solutions`` and the ``request`` -> ``plan``: the grasp motion of the first candidate that plans end to
    end (see the module's docstring)."""

    def __init__(self, planning: PlanningScene, robot: str, options: GraspMotionOptions | None = None):
        super().__init__()
        self._planning, self._robot = planning, robot
        self._options = options or GraspMotionOptions()
        self._solutions = self.DeclareAbstractInputPort("solutions", AbstractValue.Make(None))
        self._request = self.DeclareAbstractInputPort("request", AbstractValue.Make(None))
        self.DeclareAbstractOutputPort("plan", lambda: AbstractValue.Make(None), self._calc)

    @property
    def options(self) -> GraspMotionOptions:
        return self._options

    def plan(self, solutions: IkSolutions | PlanFailure | None, request: PlanRequest | None
             ) -> GraspPlan | PlanFailure | None:
        if not isinstance(solutions, IkSolutions) or request is None:
            return solutions
        self._planning.use_world(solutions.targets.world)
        if len(solutions.targets.objects) == 1:
            plan = self._plan_object(solutions, 0, solutions.targets.q_plant, request.q_posture)
        else:
            plan = self._plan_together(solutions, request.q_posture)
        plan.info["scene"] = solutions.targets.info  # what the transform found (e.g. the planning scene's build)
        return plan

    def _calc(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self.plan(self._solutions.Eval(context), self._request.Eval(context)))

    def _plan_object(self, solutions: IkSolutions, index: int, q_plant: np.ndarray, q_now: np.ndarray
                     ) -> GraspPlan | PlanFailure:
        """Object ``index``'s first candidate whose whole motion plans from ``q_now`` in the scene ``q_plant``
        (at most MAX_CANDIDATES tried)."""
        failures: list[PlanFailure] = []
        several = len(solutions.targets.objects) > 1  # the arms planned before stand elsewhere than IK saw them
        for candidate in solutions.candidates[index]:
            if candidate.target is None:
                failures.append(PlanFailure("unreachable", candidate.ik.reason))
                continue
            q_pregrasp = candidate.ik.q
            if several:
                q_pregrasp = q_now.copy()
                rows = self._planning.arm(self._robot, candidate.ik.arm).arm_in_posture
                q_pregrasp[rows] = candidate.ik.q[rows]
            plan = plan_grasp_motion(self._planning, q_plant, self._robot, candidate.target, q_now, q_pregrasp,
                                     self._options)
            if isinstance(plan, GraspPlan):
                return plan
            failures.append(plan)
        if not failures:
            return PlanFailure("unreachable", "no grasp target")
        first = failures[0]
        more = f" ({len(failures) - 1} other candidates failed too)" if len(failures) > 1 else ""
        return PlanFailure(first.outcome, first.reason + more, first.info)

    def _plan_together(self, solutions: IkSolutions, q_now: np.ndarray) -> GraspPlan | PlanFailure:
        """Each object by its own arm (the arms of its targets), planned one arm after the other with those
        planned before standing where the next would meet them: at their grasp, else (their paths crossing
        the next's way in) at their pre-grasp, else (the lifts meeting) at their lift's end; in each order; then
        run together and checked. ``info["standing"]`` says which."""
        arms = [tuple(next(iter(alternatives)).keys()) for alternatives in solutions.targets.objects]
        failures = []
        for standing in ("approach", "to_pregrasp", "lift"):
            for order in (list(range(len(arms))), list(range(len(arms)))[::-1]):
                plan = self._plan_in_order(solutions, q_now, order, arms, standing)
                if isinstance(plan, GraspPlan):
                    plan.info["arm"] = "both" if len(arms) == 2 else "all"
                    plan.info["standing"] = standing
                    return plan
                failures.append(plan)
        return failures[0]

    def _plan_in_order(self, solutions: IkSolutions, q_now: np.ndarray, order: list[int],
                       arms: list[tuple[str, ...]], standing: str = "approach") -> GraspPlan | PlanFailure:
        planning, robot = self._planning, self._robot
        indices = posture_indices(planning.station, robot)
        q_plant = np.array(solutions.targets.q_plant, dtype=float)
        plans: dict[int, GraspPlan] = {}
        q_start = q_now.copy()
        q_plant[indices] = q_start
        for index in order:
            plan = self._plan_object(solutions, index, q_plant, q_start)
            arm = arms[index][0]
            if isinstance(plan, PlanFailure):
                reason = plan.reason if plan.reason.startswith(f"{arm} arm") else f"{arm} arm: {plan.reason}"
                return PlanFailure(plan.outcome, reason, {"arm": arm})
            plans[index] = plan
            rows = planning.arm(robot, plan.info["arm"]).arm_in_posture
            phase = getattr(plan, standing)  # the planned arm stands at this phase's end for the next
            q_start[rows] = phase.value(phase.end_time()).ravel()[rows]
            q_plant[indices] = q_start
        # Each plan starts from its own q_start; only its arm's entries are taken, so all start from q_now.
        allowed = tuple(t.object for alternatives in solutions.targets.objects
                        for t in next(iter(alternatives)).values())
        return run_together(planning, q_plant, robot, [plans[i] for i in range(len(arms))], allowed)


def run_together(planning: PlanningScene, q_plant: np.ndarray, robot: str, plans: list[GraspPlan],
                 allowed: tuple[str, ...] = ()) -> GraspPlan | PlanFailure:
    """``plans`` (each moving its ``info["arm"]``) merged into one and checked phase by phase against
    TOGETHER_CLEARANCE (approach and lift may touch the ``allowed`` objects, one per plan: the one it grasps, which
    its arm carries in the lift, where the other arms must keep clear of it). Where a phase fails, one arm
    waits: held at its start for WAIT_FRACTIONS of the longest other arm's phase, the shortest wait first, until
    the phase is clear; ``info["waits"]`` lists each wait (phase, arm, delay_s)."""
    moving = [p.info["arm"] for p in plans]
    rows = [planning.arm(robot, arm).arm_in_posture for arm in moving]
    carried = _carried(planning, q_plant, robot, plans, allowed)

    def short(plan: GraspPlan, phase: str) -> tuple[float, str] | None:
        """The first clearance of ``plan``'s ``phase`` found short of TOGETHER_CLEARANCE and its pair, else None."""
        clearance = TOGETHER_CLEARANCE[phase]
        distance, pair = check_arms_trajectory(planning, q_plant, robot, moving, getattr(plan, phase), clearance,
                                               () if phase == "to_pregrasp" else allowed, stop_short=True,
                                               carried=carried if phase == "lift" else ())
        return (distance, pair) if distance < clearance - DISTANCE_SLACK else None

    delays: dict[str, list[float]] = {}
    both, waits = merge_plans(plans, rows), []
    for phase in TOGETHER_CLEARANCE:
        failed = short(both, phase)
        if failed is None:
            continue
        durations = [getattr(p, phase).end_time() for p in plans]
        offsets = sorted((fraction * max(d for j, d in enumerate(durations) if j != k), k)
                         for fraction in WAIT_FRACTIONS for k in range(len(plans)))
        for delay, k in offsets:
            waited = {**delays, phase: [delay if j == k else 0.0 for j in range(len(plans))]}
            candidate = merge_plans(plans, rows, waited)
            if short(candidate, phase) is None:
                both, delays = candidate, waited
                waits.append({"phase": phase, "arm": moving[k], "delay_s": round(delay, 3)})
                break
        else:
            distance, pair = failed
            return PlanFailure("planning_failed", f"together, the arms' {phase} passes {pair} at "
                                                  f"{distance * 1e3:.1f} mm, and waiting did not help (each arm in "
                                                  f"turn held up to {max(WAIT_FRACTIONS)} times the other's {phase})",
                               {"arm": "both"})
    both.info["waits"] = waits
    return both


def _carried(planning: PlanningScene, q_plant: np.ndarray, robot: str, plans: list[GraspPlan],
             objects: tuple[str, ...]) -> list[tuple[str, Body, RigidTransform]]:
    """(arm, body, X_GB) of each plan's object (``objects[i]``, a free body of the planning scene at its pose in
    ``q_plant``) in its arm's tool frame G at the end of the approach, where the gripper closes on it."""
    if len(objects) != len(plans):
        return []
    station = planning.station
    carried = []
    for plan, name in zip(plans, objects):
        body = station.object_body(name)
        if not body.is_floating_base_body():
            continue
        scene = planning.arm(robot, plan.info["arm"])
        q_grasp = np.array(q_plant, dtype=float)
        q_grasp[posture_indices(station, robot)] = plan.approach.value(plan.approach.end_time()).ravel()
        station.plant.SetPositions(scene.plant_context, np.array(q_plant, dtype=float))
        X_WB = body.EvalPoseInWorld(scene.plant_context)
        carried.append((plan.info["arm"], body, scene.X_WG(q_grasp).inverse() @ X_WB))
    return carried


class TrajectorySource(LeafSystem):
    """Plays the plan the planner's ``mode`` input carries: ``position_command`` is the phase trajectory's
    value (held at its end; the planner's hold posture between phases), ``velocity_command`` and
    ``acceleration_command`` its derivatives (feedforward for the station's PD and inverse dynamics)."""

    def __init__(self, q_home: np.ndarray):
        super().__init__()
        self._q_home = np.asarray(q_home, float)
        n = len(self._q_home)
        self._mode = self.DeclareAbstractInputPort("mode", AbstractValue.Make(PlannerStatus(q_hold=self._q_home)))
        self.DeclareVectorOutputPort("position_command", n, self._calc_position)
        self.DeclareVectorOutputPort("velocity_command", n, self._calc_velocity)
        self.DeclareVectorOutputPort("acceleration_command", n, self._calc_acceleration)

    def _calc_position(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(commanded_posture(self._mode.Eval(context), context.get_time()))

    def _calc_velocity(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(commanded_velocity(self._mode.Eval(context), context.get_time()))

    def _calc_acceleration(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(commanded_velocity(self._mode.Eval(context), context.get_time(), order=2))
