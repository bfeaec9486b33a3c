"""Dual-arm plans that wait: a phase merged with one arm held at its start for a while, and the search for the
wait that keeps two arms whose paths cross apart."""

import numpy as np
import pytest
from helpers import planning_for
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.trajectories import PiecewisePolynomial

from drake_grasp.pipelines.trained_grasp.dual_arm import DualTrialResult, dual_design
from drake_grasp.pipelines.trained_grasp.experiment import EXPERIMENT, summarise
from drake_grasp.planning.ik import IkOptions, plant_positions, solve_arm_ik
from drake_grasp.planning.motion_systems import TOGETHER_CLEARANCE, run_together
from drake_grasp.planning.planner import GraspPlan, PlanFailure, merge_plans
from drake_grasp.planning.trajectory import check_arms_trajectory

ARMS = ("right", "left")


def _path(qs, duration):
    """Straight joint-space legs through postures ``qs``, evenly timed over ``duration``."""
    return PiecewisePolynomial.FirstOrderHold(np.linspace(0.0, duration, len(qs)), np.column_stack(qs))


def _still(q):
    return _path([q, q], 0.5)


def _plan(arm, qs, duration=2.0):
    """A hand-made plan of ``arm``: to_pregrasp through ``qs``, then standing (approach and lift)."""
    return GraspPlan((f"{arm}_gripper",), _path(qs, duration), _still(qs[-1]), _still(qs[-1]), 0.08,
                     info={"arm": arm})


def test_a_delayed_plan_holds_its_start_then_follows_its_own_path_at_its_own_speed():
    q0 = np.zeros(4)
    a = GraspPlan(("right",), _path([q0, [1, 1, 0, 0]], 2.0), _still([1, 1, 0, 0]), _still([1, 1, 0, 0]), 0.08)
    b = GraspPlan(("left",), _path([q0, [0, 0, 1, 1]], 1.0), _still([0, 0, 1, 1]),
                  _path([[0, 0, 1, 1], [0, 0, 2, 2]], 3.0), 0.08)
    rows = [np.array([0, 1]), np.array([2, 3])]
    both = merge_plans([a, b], rows, {"to_pregrasp": [0.0, 1.5]})
    assert both.to_pregrasp.end_time() == pytest.approx(2.5)  # max(0 + 2, 1.5 + 1)
    np.testing.assert_allclose(both.to_pregrasp.value(1.0).ravel(), [0.5, 0.5, 0, 0], atol=0.02)  # b still waits
    np.testing.assert_allclose(both.to_pregrasp.value(2.0).ravel(), [1, 1, 0.5, 0.5], atol=0.02)  # a done, b halfway
    np.testing.assert_allclose(both.to_pregrasp.value(2.5).ravel(), [1, 1, 1, 1], atol=1e-9)
    # A phase without delays keeps the default: as long as the slowest, the others slowed to fit.
    assert both.lift.end_time() == 3.0
    np.testing.assert_allclose(both.lift.value(1.5).ravel(), [1, 1, 1.5, 1.5], atol=0.02)
    undelayed = merge_plans([a, b], rows)
    assert undelayed.to_pregrasp.end_time() == 2.0
    np.testing.assert_allclose(undelayed.to_pregrasp.value(1.0).ravel(), [0.5, 0.5, 0.5, 0.5], atol=0.02)


@pytest.fixture
def pr2(shipped_station):
    """The dual-arm station, its context at home, and arm -> (hand in the middle, hand on its own side)."""
    station = shipped_station("pr2_dual")
    context = station.diagram.CreateDefaultContext()
    station.initialize(context)
    home = station.robots["pr2"].home

    def hand_at(arm, y):
        ik = solve_arm_ik(planning_for(station), plant_positions(station, context), ("pr2", arm), RigidTransform(RotationMatrix(), [0.45, y, 1.15]),
                          IkOptions(min_distance=None))
        assert ik.success, ik.reason
        q, rows = home.copy(), planning_for(station).arm("pr2", arm).arm_in_posture
        q[rows] = ik.q[rows]
        return q

    postures = {arm: (hand_at(arm, 0.0), hand_at(arm, side)) for arm, side in zip(ARMS, (-0.3, 0.3))}
    return station, context, home, postures


def test_arms_whose_paths_cross_clear_each_other_when_one_waits(pr2):
    station, context, home, postures = pr2
    # Each hand passes through the middle, halfway, on its way to its own side: together they meet there.
    plans = [_plan(arm, [home, *postures[arm]]) for arm in ARMS]
    clearance = TOGETHER_CLEARANCE["to_pregrasp"]
    rows = [planning_for(station).arm("pr2", arm).arm_in_posture for arm in ARMS]
    together = merge_plans(plans, rows).to_pregrasp
    distance, pair = check_arms_trajectory(planning_for(station), plant_positions(station, context), "pr2", list(ARMS), together, clearance)
    assert distance < 0.0 and pair.count("pr2::") == 2  # the hands collide
    both = run_together(planning_for(station), plant_positions(station, context), "pr2", plans)
    assert isinstance(both, GraspPlan), both.reason
    assert both.info["waits"] == [{"phase": "to_pregrasp", "arm": "right", "delay_s": 0.5}]  # 0.25 of the left's 2 s
    assert both.to_pregrasp.end_time() == pytest.approx(2.5)
    np.testing.assert_allclose(both.to_pregrasp.value(0.4).ravel()[rows[0]], home[rows[0]], atol=1e-3)  # waiting
    assert check_arms_trajectory(planning_for(station), plant_positions(station, context), "pr2", list(ARMS), both.to_pregrasp, clearance)[0] >= clearance
    apart = run_together(planning_for(station), plant_positions(station, context), "pr2", [_plan(arm, [home, postures[arm][1]]) for arm in ARMS])
    assert isinstance(apart, GraspPlan) and apart.info["waits"] == []


def test_arms_that_end_in_the_same_place_fail_though_either_waits(pr2):
    station, context, home, postures = pr2
    failure = run_together(planning_for(station), plant_positions(station, context), "pr2", [_plan(arm, [home, postures[arm][0]]) for arm in ARMS])
    assert isinstance(failure, PlanFailure) and failure.outcome == "planning_failed"
    assert "to_pregrasp" in failure.reason and "waiting did not help" in failure.reason


def test_dual_arm_records_and_the_report_carry_the_waits(tmp_path):
    spec = dual_design(1)[0]
    wait = {"phase": "to_pregrasp", "arm": "right", "delay_s": 0.5}
    records = [DualTrialResult(spec, 1, "success", waits=[wait, {**wait, "phase": "lift"}]).record(),
               DualTrialResult(spec, 1, "success", waits=[]).record(),
               DualTrialResult(spec, 1, "unreachable").record(),
               EXPERIMENT.failed(spec, "RuntimeError: boom", seed=1, sensing="ideal")]
    assert records[0]["waits"][0] == wait and records[1]["waits"] == [] and records[2]["waits"] is None
    assert records[3]["waits"] is None
    fields, body = summarise(records, tmp_path)
    assert fields["dual_arm"]["trials_waited"] == 1 and fields["dual_arm"]["waits"] == 2
    assert "an arm waited for the other in 1 trials (2 waits)" in body


def test_an_object_an_arm_carries_moves_with_it_in_the_check(pr2):
    """The together check moves each carried object with its arm's tool frame: the left arm carrying the left
    object where the right hand stands is a collision, though the object at its own place is clear of it."""
    station, context, home, postures = pr2
    planning = planning_for(station)
    q_plant = plant_positions(station, context)
    q = home.copy()
    right, left = (planning.arm("pr2", arm) for arm in ARMS)
    q[right.arm_in_posture] = postures["right"][1][right.arm_in_posture]  # the right hand out at y = -0.3
    standing = _still(q)
    body = station.object_body("left_object")
    q_check = q_plant.copy()
    q_check[planning.arm("pr2", "right").posture_indices] = q
    X_WG_left, X_WG_right = left.X_WG(q_check), right.X_WG(q_check)
    X_GB = X_WG_left.inverse() @ X_WG_right  # carried by the left arm into the right hand
    clear = check_arms_trajectory(planning, q_plant, "pr2", list(ARMS), standing, 0.0)[0]
    carried = check_arms_trajectory(planning, q_plant, "pr2", list(ARMS), standing, 0.0,
                                    carried=[("left", body, X_GB)])
    assert clear > 0.02 and carried[0] < 0.0 and "left_object" in carried[1]
