"""Dual-arm trained grasping, the paper's future work: two objects presented at once (``pr2_dual``: a tripod
in front of the right arm, a hand in front of the left), each seen by the head camera, each grasped with its
taught grasp by its own arm, both arms planned together and checked against each other along the whole motion.

A trial is a :class:`~drake_grasp.experiments.trained_grasp.TrialSpec` whose ``object`` and ``grasp`` name
the pair ("wrench+screwdriver", "top+top"), ``holder`` "tripod+hand" and ``side`` "both"; it succeeds when
both objects are held after the lift, each within the single-arm tolerance of its taught grasp.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context

from drake_grasp.experiments.trained_grasp import (
    ROBOT,
    TrialResult,
    TrialRun,
    TrialSpec,
    _fill_common,
    held_objects_rig,
    look_at,
    plan_grasp,
    planning_scene,
    score_hold,
    search_looks,
)
from drake_grasp.grasping.taught import TaughtGrasp
from drake_grasp.perception.pose import PoseEstimate
from drake_grasp.planning.ik import DISTANCE_SLACK, arm_scene, posture_indices
from drake_grasp.planning.planner import GraspPlan, PlanFailure, merge_plans
from drake_grasp.planning.trajectory import check_arms_trajectory
from drake_grasp.scenarios.station import Station

ARMS = ("right", "left")  # hold 0 (tripod) for the right arm, hold 1 (hand) for the left
HOLDERS = ("tripod", "hand")
LATERAL = (0.10, 0.22)  # m: both objects within the head camera's view when it looks straight ahead
# (right object, grasp), (left object, grasp), cycled through by the design. Two of the same tool would carry
# the same marker colours at the same span: vision could not tell which is which.
PAIRS = [(("wrench", "top"), ("screwdriver", "top")), (("screwdriver", "top"), ("wrench", "side")),
         (("wrench", "side"), ("screwdriver", "top")), (("screwdriver", "top"), ("wrench", "top"))]
CLEARANCE = {"to_pregrasp": 0.005, "approach": 0.002, "lift": 0.002}  # m between the arms and everything else


def dual_design(trials: int, first_index: int = 0) -> list[TrialSpec]:
    """``trials`` dual-arm trials cycling through :data:`PAIRS`, numbered from ``first_index``."""
    specs = []
    for k in range(trials):
        (right, right_grasp), (left, left_grasp) = PAIRS[k % len(PAIRS)]
        specs.append(TrialSpec(first_index + k, f"{right}+{left}", f"{right_grasp}+{left_grasp}", "+".join(HOLDERS),
                               "both"))
    return specs


def run_dual_trial(spec: TrialSpec, seed: int, grasps: dict[tuple[str, str, str], TaughtGrasp],
                   keep_frames: bool = False, meshcat: Meshcat | None = None) -> TrialResult:
    """One dual-arm trial; ``grasps`` keyed by (object, grasp, arm)."""
    start = time.perf_counter()
    objects, kinds = spec.object.split("+"), spec.grasp.split("+")
    missing = [f"{o} {g} ({arm} arm)" for o, g, arm in zip(objects, kinds, ARMS) if (o, g, arm) not in grasps]
    if missing:
        return TrialResult(spec, seed, "no_taught_grasp", reason=f"no taught grasp for {', '.join(missing)}")
    taught = [grasps[(o, g, arm)] for o, g, arm in zip(objects, kinds, ARMS)]
    rig = held_objects_rig(HOLDERS, tuple(objects), "pr2_dual", meshcat)
    rng = np.random.default_rng([seed, spec.trial])
    trial = TrialRun(rig)
    q_home = look_at(rig.station, trial.context, "both")
    X_WO_true0 = [trial.present(i, rng, objects[i], ARMS[i], taught[i].X_OG, LATERAL) for i in range(2)]
    rig.plan_context.update(plan=_plan_both, station=rig.station, context=trial.context, taught=taught,
                            instances=rig.instances, symmetries=[m.symmetry for m in rig.methods])
    status, touched, frames = trial.run(q_home, search_looks(rig.station, "both"), keep_frames)
    result = TrialResult(spec, seed, "planning_failed")
    _fill_common(result, status, X_WO_true0)
    if status.mode.value == "done":
        result.arm = "both"
        scores = [score_hold(rig.station, trial.context, i, ARMS[i], X_WO_true0[i], taught[i].X_OG,
                             rig.methods[i].symmetry, touched[i], HOLDERS[i]) for i in range(2)]
        failed = [(arm, s) for arm, s in zip(ARMS, scores) if s[0] != "success"]
        result.outcome = failed[0][1][0] if failed else "success"
        result.reason = "; ".join(f"{arm} arm: {s[1]}" for arm, s in failed)
        result.translation_error_mm = max(s[2] for s in scores)
        result.rotation_error_deg = max(s[3] for s in scores)
    if keep_frames:
        result.frames = frames
    result.wall_time_s = time.perf_counter() - start
    return result


def _plan_both(shared: dict, estimates: list[PoseEstimate], q_now: np.ndarray) -> GraspPlan | PlanFailure:
    """Each arm's grasp of its object, planned as in the single-arm trials with the other object as an
    obstacle, then run together and checked: the arms against each other and everything else."""
    station: Station = shared["station"]
    context: Context = shared.setdefault("scene", station.diagram.CreateDefaultContext())
    poses = planning_scene(station, context, shared["context"], estimates, shared["symmetries"])
    # One arm, then the other with the first standing at its grasp (where they would meet); right first, then
    # left first. Together they must pass the joint check.
    failures = []
    for order in (ARMS, ARMS[::-1]):
        both = _plan_in_order(station, context, shared, poses, q_now, order)
        if isinstance(both, GraspPlan):
            both.info["arm"] = "both"
            return both
        failures.append(both)
    return failures[0]


def _plan_in_order(station: Station, context: Context, shared: dict, poses: list[RigidTransform],
                   q_now: np.ndarray, order: tuple[str, ...]) -> GraspPlan | PlanFailure:
    """Both arms' grasps of the objects at ``poses`` in the planning scene ``context``, the arms in ``order``."""
    plans: dict[str, GraspPlan] = {}
    q_start = q_now.copy()
    _set_posture(station, context, q_start)
    for arm in order:
        i = ARMS.index(arm)
        plan = plan_grasp(station, context, poses[i], {arm: shared["taught"][i]}, shared["symmetries"][i],
                          shared["instances"][i], arm, q_start)
        if isinstance(plan, PlanFailure):
            reason = plan.reason if plan.reason.startswith(f"{arm} arm") else f"{arm} arm: {plan.reason}"
            return PlanFailure(plan.outcome, reason, {"arm": arm})
        plans[arm] = plan
        rows = arm_scene(station, ROBOT, arm).arm_in_posture
        q_start[rows] = plan.approach.value(plan.approach.end_time()).ravel()[rows]
        _set_posture(station, context, q_start)
    # Each plan starts from its own q_start; only its arm's entries are taken, so all start from q_now.
    both = merge_plans([plans[arm] for arm in ARMS], [arm_scene(station, ROBOT, arm).arm_in_posture for arm in ARMS])
    for phase, clearance in CLEARANCE.items():
        allowed = () if phase == "to_pregrasp" else tuple(shared["instances"])
        distance, pair = check_arms_trajectory(station, context, ROBOT, list(ARMS), getattr(both, phase), clearance,
                                               allowed)
        if distance < clearance - DISTANCE_SLACK:
            return PlanFailure("planning_failed", f"together, the arms' {phase} passes {pair} at "
                                                  f"{distance * 1e3:.1f} mm", {"arm": "both"})
    return both


def _set_posture(station: Station, context: Context, q: np.ndarray) -> None:
    """The robot's posture vector ``q`` into the planning scene."""
    q_plant = station.plant.GetPositions(station.plant_context(context))
    q_plant[posture_indices(station, ROBOT)] = q
    station.plant.SetPositions(station.plant_context(context), q_plant)
