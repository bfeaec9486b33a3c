"""Poisoned truth (trained-grasp): what only the simulator knows - where the holder stands and how it grips, the
presented object's true pose and its identity - moved or swapped after the presentation while the images stay the
same; the plan does not change."""

import numpy as np
import pytest
from pydrake.math import RigidTransform

from drake_grasp.pipelines.trained_grasp import trial as tg
from drake_grasp.pipelines.trained_grasp.experiment import paper_design, shipped_grasps


@pytest.fixture(scope="module")
def captured():
    """The request of a realistic trial (the wrench on a tripod) as its grasp transform received it."""
    requests = []
    original = tg.TaughtGraspTransform.targets

    def spy(self, request, task):
        requests.append(request)
        return original(self, request, task)

    tg.TaughtGraspTransform.targets = spy
    try:
        spec = next(s for s in paper_design() if s.object == "wrench" and s.holder == "tripod")
        result = tg.run_trial(spec, 20261229, shipped_grasps())
    finally:
        tg.TaughtGraspTransform.targets = original
    assert result.recognised == "wrench" and requests
    return spec, requests[-1]


def _plan(rig: tg.HeldObjectsRig, request, grasp: str):
    """The rig's own blocks in turn, as the diagram runs them: transform -> IK -> trajectory optimisation."""
    trial = rig.trial
    task = tg.TaughtTask([tg.taught_objects(rig.recogniser, shipped_grasps(), grasp)])
    return trial.trajectory_optimization.plan(trial.ik.solutions(trial.grasp_transform.transform.targets(
        request, task), request), request)


def _same(a, b) -> bool:
    times = np.linspace(0.0, a.to_pregrasp.end_time(), 7)
    return (a.info["arm"] == b.info["arm"] and a.to_pregrasp.end_time() == b.to_pregrasp.end_time()
            and all(np.allclose(a.to_pregrasp.value(t), b.to_pregrasp.value(t)) for t in times)
            and np.allclose(a.approach.value(a.approach.end_time()), b.approach.value(b.approach.end_time())))


def test_the_holder_and_the_objects_truth_move_no_decision(captured):
    spec, request = captured
    rig = tg.trial_rig(spec.holder, spec.object)
    honest = _plan(rig, request, spec.grasp)
    assert hasattr(honest, "to_pregrasp"), honest
    station, belief = rig.station, rig.trial.planning.belief
    plant_context = station.plant_context(belief)
    # In the belief the planners work in (the trial's own context was never theirs): the tripod moved to grip
    # where the honest plan puts the gripper before its approach (a planner that read it could not go there),
    # the wrench's body left somewhere else.
    arm = honest.info["arm"]
    task = tg.TaughtTask([tg.taught_objects(rig.recogniser, shipped_grasps(), spec.grasp)])
    targets = rig.trial.grasp_transform.transform.targets(request, task)
    X_WG_pregrasp = next(a[arm].X_WG_pregrasp for a in targets.objects[0] if arm in a)
    tg.pose_holder(station, plant_context, X_WG_pregrasp)
    station.plant.SetFreeBodyPose(plant_context, station.object_body("wrench"), RigidTransform([0.9, 0.4, 1.5]))
    assert _same(honest, _plan(rig, request, spec.grasp))


def test_the_presented_objects_identity_moves_no_decision(captured):
    """The same images planned in a rig whose station presents a screwdriver: the robot plans for what it
    recognised (the wrench), not for what the simulator holds."""
    spec, request = captured
    honest = _plan(tg.trial_rig(spec.holder, spec.object), request, spec.grasp)
    swapped = _plan(tg.trial_rig(spec.holder, "screwdriver"), request, spec.grasp)
    assert hasattr(swapped, "to_pregrasp"), swapped
    assert _same(honest, swapped)
