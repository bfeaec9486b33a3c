"""The grasp planner state machine: looking again while an object is missing, and plans run together."""

import numpy as np
from pydrake.math import RigidTransform
from pydrake.trajectories import PiecewisePolynomial

from drake_grasp.perception.pose import PoseEstimate
from drake_grasp.planning.planner import GraspPlan, GraspPlanner, Mode, PlanFailure, merge_plans


def _line(q0, q1, duration):
    return PiecewisePolynomial.FirstOrderHold([0.0, duration], np.column_stack([q0, q1]))


def test_planner_looks_again_then_keeps_each_objects_first_estimate():
    q_home, looks = np.zeros(3), [np.array([0.5, 0.0, 0.0]), np.array([-0.5, 0.0, 0.0])]
    calls = []

    def plan(estimates, q):
        calls.append([e.X_WO.translation()[0] for e in estimates])
        return PlanFailure("unreachable", "test")

    planner = GraspPlanner(plan, q_home, {"g": 0.08}, timeout=0.3, objects=2)
    context = planner.CreateDefaultContext()
    planner.reset(context, q_home, looks)
    planner.GetInputPort("position_measured").FixValue(context, q_home)
    seen = PoseEstimate(True, RigidTransform([1.0, 0, 0]), 1.0, "", {})
    missing = PoseEstimate.invalid("no green marker")
    ports = [planner.GetInputPort(f"estimate_{i}") for i in range(2)]
    ports[0].FixValue(context, seen)
    ports[1].FixValue(context, missing)
    from pydrake.systems.analysis import Simulator

    simulator = Simulator(planner, context)
    simulator.AdvanceTo(0.8)  # home 0.2 s, then 0.3 s of looking, then the first look
    assert planner.status(context).mode == Mode.GET_POSE
    np.testing.assert_allclose(planner.GetOutputPort("position_command").Eval(context), looks[0])
    # From the first look only the second object is seen; the first keeps its estimate from before.
    ports[0].FixValue(context, missing)
    ports[1].FixValue(context, PoseEstimate(True, RigidTransform([2.0, 0, 0]), 1.0, "", {}))
    simulator.AdvanceTo(1.0)
    assert calls == [[1.0, 2.0]] and planner.status(context).mode == Mode.FAILED


def test_planner_fails_with_no_detection_when_every_look_is_spent():
    planner = GraspPlanner(lambda e, q: PlanFailure("x", "never called"), np.zeros(2), {"g": 0.08}, timeout=0.2)
    context = planner.CreateDefaultContext()
    planner.reset(context, np.zeros(2), [np.ones(2)])
    planner.GetInputPort("position_measured").FixValue(context, np.zeros(2))
    planner.GetInputPort("estimate").FixValue(context, PoseEstimate.invalid("no yellow marker"))
    from pydrake.systems.analysis import Simulator

    Simulator(planner, context).AdvanceTo(1.0)
    status = planner.status(context)
    assert status.mode == Mode.FAILED and status.failure.outcome == "no_detection"
    assert [mode for mode, _ in status.history].count("look") == 1


def test_merged_plans_last_as_long_as_the_slowest_and_keep_each_arms_path():
    q0 = np.zeros(4)
    a = GraspPlan(("right",), _line(q0, [1, 1, 0, 0], 2.0), _line([1, 1, 0, 0], [2, 2, 0, 0], 1.0),
                  _line([2, 2, 0, 0], [3, 3, 0, 0], 1.0), 0.08)
    b = GraspPlan(("left",), _line(q0, [0, 0, 1, 1], 1.0), _line([0, 0, 1, 1], [0, 0, 2, 2], 3.0),
                  _line([0, 0, 2, 2], [0, 0, 3, 3], 0.5), 0.08)
    both = merge_plans([a, b], [np.array([0, 1]), np.array([2, 3])])
    assert both.grippers == ("right", "left")
    assert [both.to_pregrasp.end_time(), both.approach.end_time(), both.lift.end_time()] == [2.0, 3.0, 1.0]
    np.testing.assert_allclose(both.to_pregrasp.value(2.0).ravel(), [1, 1, 1, 1], atol=1e-9)
    np.testing.assert_allclose(both.approach.value(1.5).ravel(), [1.5, 1.5, 1.5, 1.5], atol=0.02)
