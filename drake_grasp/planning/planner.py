"""The grasp planner: a LeafSystem state machine shared by the pipelines.

HOME -> GET_POSE -> PRE_GRASP -> GRASP -> CLOSE -> RELEASE_HOLD -> LIFT -> DONE, or FAILED with an
outcome. In GET_POSE it waits for a valid pose estimate of every object (an object's first valid estimate is
kept: the objects wait to be grasped); when one is still missing after ``timeout`` it looks again from the next
of ``looks`` (postures, e.g. the head turned), and fails with ``no_detection`` when none is left. Then it asks
the pipeline's ``plan`` function for a :class:`GraspPlan` (IK, trajectory optimisation: the pipeline decides
where to grasp); from then on it plays the plan's joint trajectories and gripper commands. RELEASE_HOLD raises the ``release_hold`` output,
on which the trial runner turns the holder's weld off (a plant parameter the planner cannot write).

Inputs: ``estimate`` (abstract :class:`PoseEstimate`; ``estimate_0`` ... ``estimate_<n-1>`` for a planner of n
objects, e.g. one per arm), ``position_measured`` (the robot's posture vector).
Outputs: ``position_command``, ``velocity_command`` (the playing trajectory's derivative, zero at rest),
``<gripper>_opening_command``, ``mode`` (abstract :class:`PlannerStatus`),
``release_hold`` (1-vector).
"""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State
from pydrake.trajectories import PiecewisePolynomial, Trajectory

from drake_grasp.perception.pose import PoseEstimate


_MERGE_SAMPLES = 30  # knots of a merged phase, at least
_MERGE_RATE = 40.0  # knots a second


class Mode(enum.Enum):
    HOME = "home"
    GET_POSE = "get_pose"
    PRE_GRASP = "pre_grasp"
    GRASP = "grasp"
    CLOSE = "close"
    RELEASE_HOLD = "release_hold"
    LIFT = "lift"
    DONE = "done"
    FAILED = "failed"


@dataclass
class GraspPlan:
    """Joint trajectories (posture vectors over time from 0) for each moving phase, and the grippers that close
    (one per arm taking part)."""

    grippers: tuple[str, ...]
    to_pregrasp: Trajectory
    approach: Trajectory
    lift: Trajectory
    open_width: float
    close_width: float = 0.0
    close_time: float = 0.8
    settle_time: float = 0.3
    info: dict = field(default_factory=dict)


@dataclass
class PlanFailure:
    outcome: str  # "unreachable", "planning_failed", ...
    reason: str
    info: dict = field(default_factory=dict)


PlanFunction = Callable[[list[PoseEstimate], np.ndarray], "GraspPlan | PlanFailure"]


@dataclass
class PlannerStatus:
    mode: Mode = Mode.HOME
    mode_start: float = 0.0
    plan: GraspPlan | None = None
    failure: PlanFailure | None = None
    estimate: PoseEstimate | None = None  # the (first) object's estimate the plan used, or the last invalid one
    estimates: list[PoseEstimate] = field(default_factory=list)  # every object's
    pose_time: float | None = None  # simulated time of the estimate used
    planning_wall_s: float | None = None
    q_hold: np.ndarray | None = None
    looks: list[np.ndarray] = field(default_factory=list)  # postures still to look from
    history: list[tuple[str, float]] = field(default_factory=list)


class GraspPlanner(LeafSystem):
    def __init__(self, plan: PlanFunction, q_home: np.ndarray, grippers: dict[str, float], period: float = 0.01,
                 home_time: float = 0.2, timeout: float = 10.0, objects: int = 1):
        """``grippers``: name -> opening commanded outside a grasp (open); ``plan`` gets the ``objects`` pose
        estimates (all valid) and the measured posture. Looks are given per run to :meth:`reset`."""
        super().__init__()
        self._plan = plan
        self._q_home = np.asarray(q_home, float)
        self._grippers = dict(grippers)
        self._home_time = home_time
        self._timeout = timeout
        n = len(self._q_home)
        names = ["estimate"] if objects == 1 else [f"estimate_{i}" for i in range(objects)]
        self._estimates = [self.DeclareAbstractInputPort(name, AbstractValue.Make(PoseEstimate.invalid("none")))
                           for name in names]
        self._measured = self.DeclareVectorInputPort("position_measured", n)
        self._status = self.DeclareAbstractState(AbstractValue.Make(PlannerStatus(q_hold=self._q_home.copy())))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort("position_command", n, self._calc_position)
        self.DeclareVectorOutputPort("velocity_command", n, self._calc_velocity)
        for name in self._grippers:
            self.DeclareVectorOutputPort(f"{name}_opening_command", 1,
                                         lambda c, o, name=name: o.SetAtIndex(0, self._opening(c, name)))
        self.DeclareAbstractOutputPort("mode", lambda: AbstractValue.Make(PlannerStatus()),
                                       lambda c, o: o.set_value(self.status(c)))
        self.DeclareVectorOutputPort("release_hold", 1, lambda c, o: o.SetAtIndex(0, float(self._released(c))))

    def reset(self, context: Context, q_home: np.ndarray, looks: list[np.ndarray] | None = None) -> None:
        """Start over in HOME, holding ``q_home`` (e.g. with the head turned for this trial); ``looks``: the
        postures to look from in turn while an object is not found."""
        context.SetAbstractState(int(self._status), PlannerStatus(
            q_hold=np.asarray(q_home, float).copy(), looks=[np.asarray(q, float) for q in looks or []]))

    def status(self, context: Context) -> PlannerStatus:
        return context.get_abstract_state(int(self._status)).get_value()

    # ------------------------------------------------------------------ the state machine
    def _update(self, context: Context, state: State) -> None:
        status: PlannerStatus = context.get_abstract_state(int(self._status)).get_value()
        t = context.get_time()
        elapsed = t - status.mode_start
        plan = status.plan
        new = None
        if status.mode == Mode.HOME and elapsed >= self._home_time:
            new = Mode.GET_POSE
        elif status.mode == Mode.GET_POSE:
            seen = [port.Eval(context) for port in self._estimates]
            kept = status.estimates or seen
            estimates = [old if old.valid else now for old, now in zip(kept, seen)]
            status = replace(status, estimates=estimates)
            missing = [e for e in estimates if not e.valid]
            if not missing:
                start = time.perf_counter()
                result = self._plan(estimates, self._measured.Eval(context).copy())
                status = replace(status, estimate=estimates[0], pose_time=t,
                                 planning_wall_s=time.perf_counter() - start)
                if isinstance(result, PlanFailure):
                    status = replace(status, failure=result)
                    new = Mode.FAILED
                else:
                    status = replace(status, plan=result)
                    new = Mode.PRE_GRASP
            elif elapsed > self._timeout and status.looks:
                # Look again from elsewhere: restart GET_POSE holding the next look posture.
                state.get_mutable_abstract_state(int(self._status)).set_value(replace(
                    status, mode_start=t, q_hold=status.looks[0], looks=status.looks[1:],
                    history=[*status.history, ("look", t)]))
                return
            elif elapsed > self._timeout:
                status = replace(status, estimate=missing[0],
                                 failure=PlanFailure("no_detection", missing[0].reason or "no pose"))
                new = Mode.FAILED
        elif status.mode == Mode.PRE_GRASP and elapsed >= plan.to_pregrasp.end_time():
            new = Mode.GRASP
        elif status.mode == Mode.GRASP and elapsed >= plan.approach.end_time() + plan.settle_time:
            new = Mode.CLOSE
        elif status.mode == Mode.CLOSE and elapsed >= plan.close_time:
            new = Mode.RELEASE_HOLD
        elif status.mode == Mode.RELEASE_HOLD and elapsed >= plan.settle_time:
            new = Mode.LIFT
        elif status.mode == Mode.LIFT and elapsed >= plan.lift.end_time() + plan.settle_time:
            new = Mode.DONE
        if new is not None:
            status = replace(status, mode=new, mode_start=t, q_hold=self._command(status, t),
                              history=[*status.history, (new.value, t)])
        state.get_mutable_abstract_state(int(self._status)).set_value(status)

    # ------------------------------------------------------------------ outputs
    @staticmethod
    def _playing(status: PlannerStatus) -> Trajectory | None:
        plan = status.plan
        return {Mode.PRE_GRASP: plan.to_pregrasp, Mode.GRASP: plan.approach, Mode.LIFT: plan.lift}.get(
            status.mode) if plan is not None else None

    def _command(self, status: PlannerStatus, t: float) -> np.ndarray:
        trajectory = self._playing(status)
        if trajectory is not None:
            return trajectory.value(min(t - status.mode_start, trajectory.end_time())).ravel()
        return status.q_hold if status.q_hold is not None else self._q_home

    def _calc_position(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._command(self.status(context), context.get_time()))

    def _calc_velocity(self, context: Context, output: BasicVector) -> None:
        status = self.status(context)
        trajectory, elapsed = self._playing(status), context.get_time() - status.mode_start
        if trajectory is None or elapsed >= trajectory.end_time():
            output.SetFromVector(np.zeros(len(self._q_home)))
        else:
            output.SetFromVector(trajectory.EvalDerivative(max(elapsed, 0.0), 1).ravel())

    def _opening(self, context: Context, gripper: str) -> float:
        status = self.status(context)
        open_width = self._grippers[gripper]
        if status.plan is None or gripper not in status.plan.grippers:
            return open_width
        closed = status.mode in (Mode.CLOSE, Mode.RELEASE_HOLD, Mode.LIFT, Mode.DONE)
        return status.plan.close_width if closed else status.plan.open_width

    def _released(self, context: Context) -> bool:
        return self.status(context).mode in (Mode.RELEASE_HOLD, Mode.LIFT, Mode.DONE)


def merge_plans(plans: list[GraspPlan], rows: list[np.ndarray]) -> GraspPlan:
    """One plan that runs ``plans`` together, plan i moving only posture entries ``rows[i]`` (its arm): each
    phase lasts as long as the slowest plan's, the others slowed to fit (the same paths at lower speeds)."""

    def together(phases: list[Trajectory]) -> Trajectory:
        duration = max(p.end_time() for p in phases)
        times = np.linspace(0.0, duration, max(_MERGE_SAMPLES, int(duration * _MERGE_RATE)))
        samples = np.column_stack([phases[0].value(t * phases[0].end_time() / duration).ravel() for t in times])
        for phase, own in zip(phases[1:], rows[1:]):
            samples[own] = np.column_stack([phase.value(t * phase.end_time() / duration).ravel() for t in times])[own]
        zero = np.zeros(samples.shape[0])
        return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(times, samples, zero, zero)

    return GraspPlan(tuple(g for p in plans for g in p.grippers), together([p.to_pregrasp for p in plans]),
                     together([p.approach for p in plans]), together([p.lift for p in plans]),
                     plans[0].open_width, plans[0].close_width, max(p.close_time for p in plans),
                     max(p.settle_time for p in plans), info={"plans": plans})
