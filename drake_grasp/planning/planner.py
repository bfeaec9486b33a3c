"""The grasp planner: the LeafSystem state machine that sequences the blocks of a grasp trial.

HOME -> GET_POSE -> PRE_GRASP -> GRASP -> CLOSE [-> RELEASE_HOLD] -> LIFT [-> PLACE -> OPEN [-> RETURN]] -> DONE,
or FAILED with an outcome. At the end of LIFT a plan with a ``hold_check`` checks the grasp (the fingers measured
apart by at least that much: something is between them; else ``dropped``); RETURN takes the arm home again. In GET_POSE it waits, once the robot is still, for a valid detection of every object (an object's first valid
detection is kept: the objects wait to be grasped); when one is still missing after ``timeout`` it looks again
from the next of ``looks`` (postures, e.g. the head turned), and fails with ``no_detection`` when none is left.
The depth frame of every look is kept, for a planning scene built from all the camera saw.

Once every object is seen, its ``request`` output carries a :class:`PlanRequest` (the kept detections, the
measured robot state, the held depth frame and the camera pose as the robot knows it), which flows through
the diagram: grasp transform -> IK -> trajectory optimisation -> back into its ``plan`` input, read in the
same update. From then on its ``mode`` output (a :class:`PlannerStatus`) drives a
:class:`~drake_grasp.planning.motion_systems.TrajectorySource` that plays the plan's joint trajectories, and the
planner commands the grippers. RELEASE_HOLD (only for a plan with ``release_hold``) is the phase in which a
holder lets go: the trial runner, who plays the holder, watches ``mode`` for it.

Inputs: ``estimate`` (abstract :class:`Detection`; ``estimate_0`` ... ``estimate_<n-1>`` for n objects),
``robot_state`` (the robot model's positions and velocities), ``position_measured`` (posture vector),
``depth_image`` and ``X_WC`` (the held frame and the camera's believed pose, optional), ``plan`` (abstract
``GraspPlan | PlanFailure | None``).
Outputs: ``request``, ``mode``, ``<gripper>_opening_command``.
"""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.common.value import AbstractValue, Value
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context, LeafSystem, State
from pydrake.systems.sensors import ImageDepth32F
from pydrake.trajectories import PiecewisePolynomial, Trajectory

from drake_grasp.grasping.targets import PlanFailure, PlanRequest
from drake_grasp.perception.camera import CameraModel, depth_with_gaps
from drake_grasp.perception.detections import Detection
from drake_grasp.profiling import Stopwatch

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
    PLACE = "place"
    OPEN = "open"
    RETURN = "return"
    DONE = "done"
    FAILED = "failed"


STILL_SPEED = 0.02  # rad/s (m/s): below it a joint is at rest, and the camera's frames are taken from where it is

#: The modes in which the plan's grippers are closed.
CLOSED_MODES = (Mode.CLOSE, Mode.RELEASE_HOLD, Mode.LIFT, Mode.PLACE)


@dataclass
class GraspPlan:
    """Joint trajectories (posture vectors over time from 0) for each moving phase, and the grippers that close
    (one per arm taking part). ``place`` (optional) carries the object on after the lift, where the gripper
    opens; ``release_hold``: a holder presents the object and lets go once the gripper has closed."""

    grippers: tuple[str, ...]
    to_pregrasp: Trajectory
    approach: Trajectory
    lift: Trajectory
    open_width: float
    close_width: float = 0.0
    close_time: float = 0.8
    settle_time: float = 0.3
    place: Trajectory | None = None
    release_hold: bool = False
    info: dict = field(default_factory=dict)
    hold_check: float | None = None  # m: the fingers' least opening after the lift that means the object is held
    to_home: Trajectory | None = None  # after OPEN, back to the posture the plan started from


@dataclass(frozen=True)
class PlannerStatus:
    """The planner's state. A value: every change makes a new one (``dataclasses.replace``), so a copy of the
    state (Drake makes one at every update) may share it instead of copying its plan and frames."""

    mode: Mode = Mode.HOME
    mode_start: float = 0.0
    plan: GraspPlan | None = None
    failure: PlanFailure | None = None
    estimate: Detection | None = None  # the (first) object's detection the plan used, or the last invalid one
    estimates: list[Detection] = field(default_factory=list)  # every object's
    pose_time: float | None = None  # simulated time of the detections used
    planning_wall_s: float | None = None
    q_hold: np.ndarray | None = None
    looks: list[np.ndarray] = field(default_factory=list)  # postures still to look from
    views: list[tuple[np.ndarray, CameraModel]] = field(default_factory=list)  # the frames of the looks done
    history: list[tuple[str, float]] = field(default_factory=list)

    def __deepcopy__(self, memo: dict) -> PlannerStatus:
        return self


#: The plan's trajectory (a GraspPlan field) that each moving mode plays.
_PLAYED = {Mode.PRE_GRASP: "to_pregrasp", Mode.GRASP: "approach", Mode.LIFT: "lift", Mode.PLACE: "place",
           Mode.RETURN: "to_home"}


def playing(status: PlannerStatus) -> Trajectory | None:
    """The trajectory the robot follows in ``status``'s mode (None: it holds ``q_hold``)."""
    field_name = _PLAYED.get(status.mode)
    return None if status.plan is None or field_name is None else getattr(status.plan, field_name)


def commanded_posture(status: PlannerStatus, t: float) -> np.ndarray:
    """The posture commanded at time ``t``: the playing trajectory's (held at its end), else ``q_hold``."""
    trajectory = playing(status)
    if trajectory is not None:
        return trajectory.value(min(t - status.mode_start, trajectory.end_time())).ravel()
    return status.q_hold


def commanded_velocity(status: PlannerStatus, t: float, order: int = 1) -> np.ndarray:
    """The playing trajectory's derivative of ``order`` (1: velocity, 2: acceleration) at ``t`` (zero at rest
    and after its end)."""
    trajectory, elapsed = playing(status), t - status.mode_start
    if trajectory is None or elapsed >= trajectory.end_time():
        return np.zeros(len(status.q_hold))
    return trajectory.EvalDerivative(max(elapsed, 0.0), order).ravel()


class GraspPlanner(LeafSystem):
    def __init__(self, q_home: np.ndarray, grippers: dict[str, float], *, num_robot_positions: int,
                 camera: CameraModel | None = None, period: float = 0.01, home_time: float = 0.2,
                 timeout: float = 10.0, objects: int = 1, fingers: dict[str, tuple[int, int]] | None = None,
                 still_speed: float = STILL_SPEED, stopwatch: Stopwatch | None = None):
        """``grippers``: name -> opening commanded outside a grasp (open); ``camera``: the intrinsics of the
        camera whose frames the detections come from (the ``depth_image`` and ``X_WC`` inputs); ``fingers``:
        gripper -> where its left and right finger joints sit in ``robot_state`` (for a plan's hold check). Looks
        are given per run to :meth:`reset`. Detections count only while the robot is still (every joint slower
        than ``still_speed``): a frame taken while the head turns is not the frame the plan's scene is seen
        from."""
        super().__init__()
        self._stopwatch = stopwatch or Stopwatch()  # its planning seconds
        self._fingers = dict(fingers or {})
        self._q_home = np.asarray(q_home, float)
        self._grippers = dict(grippers)
        self._home_time = home_time
        self._timeout = timeout
        self._still_speed = still_speed
        self._camera = camera
        n = len(self._q_home)
        names = ["estimate"] if objects == 1 else [f"estimate_{i}" for i in range(objects)]
        self._estimates = [self.DeclareAbstractInputPort(name, AbstractValue.Make(Detection.invalid("none")))
                           for name in names]
        self._measured = self.DeclareVectorInputPort("position_measured", n)
        self._robot_state = self.DeclareVectorInputPort("robot_state", 2 * num_robot_positions)
        self._num_robot_positions = num_robot_positions
        width, height = (camera.width, camera.height) if camera is not None else (1, 1)
        self._depth = self.DeclareAbstractInputPort("depth_image", Value(ImageDepth32F(width, height)))
        self._X_WC = self.DeclareAbstractInputPort("X_WC", Value(RigidTransform()))
        self._plan = self.DeclareAbstractInputPort("plan", AbstractValue.Make(None))
        self._status = self.DeclareAbstractState(AbstractValue.Make(PlannerStatus(q_hold=self._q_home.copy())))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        state = {self.abstract_state_ticket(self._status)}
        inputs = {self.input_port_ticket(p.get_index()) for p in
                  [*self._estimates, self._measured, self._robot_state, self._depth, self._X_WC]}
        self.DeclareAbstractOutputPort("request", lambda: AbstractValue.Make(None), self._calc_request,
                                       prerequisites_of_calc=state | inputs | {self.time_ticket()})
        for name in self._grippers:
            self.DeclareVectorOutputPort(f"{name}_opening_command", 1,
                                         lambda c, o, name=name: o.SetAtIndex(0, self._opening(c, name)),
                                         prerequisites_of_calc=state)
        self.DeclareAbstractOutputPort("mode", lambda: AbstractValue.Make(PlannerStatus()),
                                       lambda c, o: o.set_value(self.status(c)), prerequisites_of_calc=state)

    @property
    def q_home(self) -> np.ndarray:
        return self._q_home.copy()

    def reset(self, context: Context, q_home: np.ndarray, looks: list[np.ndarray] | None = None) -> None:
        """Start over in HOME, holding ``q_home`` (e.g. with the head turned for this trial); ``looks``: the
        postures to look from in turn while an object is not found."""
        context.SetAbstractState(int(self._status), PlannerStatus(
            q_hold=np.asarray(q_home, float).copy(), looks=[np.asarray(q, float) for q in looks or []]))

    def status(self, context: Context) -> PlannerStatus:
        return context.get_abstract_state(int(self._status)).get_value()

    # ------------------------------------------------------------------ what the blocks are asked
    def _kept(self, context: Context) -> list[Detection]:
        """Each object's kept detection, else the one seen now."""
        status = self.status(context)
        seen = [port.Eval(context) for port in self._estimates]
        kept = status.estimates or seen
        return [old if old.valid else now for old, now in zip(kept, seen)]

    def _calc_request(self, context: Context, output: AbstractValue) -> None:
        status = self.status(context)
        detections = self._kept(context) if status.mode == Mode.GET_POSE else []
        if not detections or not all(d.valid for d in detections):
            output.set_value(None)
            return
        depth, camera = self._view(context) or (None, None)
        views = [*status.views, (depth, camera)] if depth is not None else list(status.views)
        q_robot = self._robot_state.Eval(context)[:self._num_robot_positions].copy()
        output.set_value(PlanRequest(detections, q_robot, self._measured.Eval(context).copy(), depth, camera,
                                     context.get_time(), views))

    def _still(self, context: Context) -> bool:
        """Whether every joint of the robot moves slower than ``still_speed`` (rad/s or m/s)."""
        velocities = self._robot_state.Eval(context)[self._num_robot_positions:]
        return bool(np.all(np.abs(velocities) < self._still_speed))

    def _view(self, context: Context) -> tuple[np.ndarray, CameraModel] | None:
        """The held depth frame (NaN: no return) and the camera as the robot believes it took it, if connected."""
        if not self._depth.HasValue(context) or self._camera is None:
            return None
        # A copy of the pose: Eval hands back the port's cache entry, which the next look's frame rewrites.
        X_WC = RigidTransform(self._X_WC.Eval(context))
        return depth_with_gaps(self._depth.Eval(context).data[:, :, 0]), self._camera.with_pose(X_WC)

    # ------------------------------------------------------------------ the state machine
    def _update(self, context: Context, state: State) -> None:
        status: PlannerStatus = self.status(context)
        t = context.get_time()
        elapsed = t - status.mode_start
        plan = status.plan
        new = None
        if status.mode == Mode.HOME and elapsed >= self._home_time:
            new = Mode.GET_POSE
        elif status.mode == Mode.GET_POSE and elapsed <= self._timeout and not self._still(context):
            return  # the head (or anything) still turns towards this look
        elif status.mode == Mode.GET_POSE:
            estimates = self._kept(context)
            status = replace(status, estimates=estimates)
            missing = [e for e in estimates if not e.valid]
            if not missing:
                start = time.perf_counter()
                with self._stopwatch.measure("planning"):
                    result = self._plan.Eval(context)  # request -> transform -> IK -> trajectories, now
                status = replace(status, estimate=estimates[0], pose_time=t,
                                 planning_wall_s=time.perf_counter() - start)
                if isinstance(result, GraspPlan):
                    status = replace(status, plan=result)
                    new = Mode.PRE_GRASP
                else:
                    status = replace(status, failure=result if isinstance(result, PlanFailure) else PlanFailure(
                        "planning_failed", "the plan input is not connected"))
                    new = Mode.FAILED
            elif elapsed > self._timeout and status.looks:
                # Look again from elsewhere (keeping this look's frame): restart GET_POSE at the next posture.
                view = self._view(context)
                state.get_mutable_abstract_state(int(self._status)).set_value(replace(
                    status, mode_start=t, q_hold=status.looks[0], looks=status.looks[1:],
                    views=[*status.views, view] if view is not None else status.views,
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
            new = Mode.RELEASE_HOLD if plan.release_hold else Mode.LIFT
        elif status.mode == Mode.RELEASE_HOLD and elapsed >= plan.settle_time:
            new = Mode.LIFT
        elif status.mode == Mode.LIFT and elapsed >= plan.lift.end_time() + plan.settle_time:
            failure = self._check_hold(context, plan)
            if failure is not None:
                status, new = replace(status, failure=failure), Mode.FAILED
            else:
                new = Mode.PLACE if plan.place is not None else Mode.DONE
        elif status.mode == Mode.PLACE and elapsed >= plan.place.end_time() + plan.settle_time:
            new = Mode.OPEN
        elif status.mode == Mode.OPEN and elapsed >= plan.close_time:
            new = Mode.RETURN if plan.to_home is not None else Mode.DONE
        elif status.mode == Mode.RETURN and elapsed >= plan.to_home.end_time():
            new = Mode.DONE
        if new is not None:
            status = replace(status, mode=new, mode_start=t, q_hold=commanded_posture(status, t),
                             history=[*status.history, (new.value, t)])
        state.get_mutable_abstract_state(int(self._status)).set_value(status)

    def _check_hold(self, context: Context, plan: GraspPlan) -> PlanFailure | None:
        """POST-PICK: ``dropped`` when a gripper of the plan closed to less than its ``hold_check`` (on nothing)."""
        if plan.hold_check is None:
            return None
        q = self._robot_state.Eval(context)
        for gripper in plan.grippers:
            left, right = self._fingers[gripper]
            opening = float(q[right] - q[left])
            if opening < plan.hold_check:
                return PlanFailure("dropped", f"post-pick check: the {gripper} closed to {opening * 1000:.1f} mm "
                                              f"(holding needs {plan.hold_check * 1000:.1f}): nothing between its fingers")
        return None

    def _opening(self, context: Context, gripper: str) -> float:
        status = self.status(context)
        open_width = self._grippers[gripper]
        if status.plan is None or gripper not in status.plan.grippers:
            return open_width
        return status.plan.close_width if status.mode in CLOSED_MODES or (
            status.mode == Mode.DONE and status.plan.place is None) else status.plan.open_width


def merge_plans(plans: list[GraspPlan], rows: list[np.ndarray], delays: dict[str, list[float]] | None = None
                ) -> GraspPlan:
    """One plan that runs ``plans`` together, plan i moving only posture entries ``rows[i]`` (its arm): each
    phase lasts as long as the slowest plan's, the others slowed to fit (the same paths at lower speeds). In a
    phase of ``delays`` (phase -> a start delay per plan, s) plan i instead holds its start for its delay, then
    moves at its own speed; the phase lasts the longest delay plus own duration."""

    def together(name: str, phases: list[Trajectory]) -> Trajectory:
        wait = (delays or {}).get(name)
        if wait is None:
            duration = max(p.end_time() for p in phases)
        else:
            duration = max(w + p.end_time() for w, p in zip(wait, phases, strict=True))

        def own(k: int, t: float) -> np.ndarray:
            """Plan k's posture at time t of the merged phase."""
            phase = phases[k]
            if wait is None:
                return phase.value(t * phase.end_time() / duration).ravel()
            return phase.value(min(max(t - wait[k], 0.0), phase.end_time())).ravel()

        times = np.linspace(0.0, duration, max(_MERGE_SAMPLES, int(duration * _MERGE_RATE)))
        samples = np.column_stack([own(0, t) for t in times])
        for k, entries in enumerate(rows[1:], start=1):
            samples[entries] = np.column_stack([own(k, t) for t in times])[entries]
        zero = np.zeros(samples.shape[0])
        return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(times, samples, zero, zero)

    return GraspPlan(tuple(g for p in plans for g in p.grippers),
                     together("to_pregrasp", [p.to_pregrasp for p in plans]),
                     together("approach", [p.approach for p in plans]), together("lift", [p.lift for p in plans]),
                     plans[0].open_width, plans[0].close_width, max(p.close_time for p in plans),
                     max(p.settle_time for p in plans), release_hold=any(p.release_hold for p in plans),
                     info={"plans": plans})
