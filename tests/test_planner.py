"""The grasp planner state machine: looking again while an object is missing, asking its blocks through
ports, and plans run together."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.trajectories import PiecewisePolynomial

from drake_grasp.perception.detections import PoseEstimate
from drake_grasp.planning.motion_systems import TrajectorySource
from drake_grasp.planning.planner import GraspPlan, GraspPlanner, Mode, PlanFailure, merge_plans


def _line(q0, q1, duration):
    return PiecewisePolynomial.FirstOrderHold([0.0, duration], np.column_stack([q0, q1]))


class _Answer(LeafSystem):
    """request -> plan: records each request it is asked for and answers with ``answer(request)``."""

    def __init__(self, answer):
        super().__init__()
        self.requests = []
        self._request = self.DeclareAbstractInputPort("request", AbstractValue.Make(None))

        def calc(context, output):
            request = self._request.Eval(context)
            if request is not None:
                self.requests.append(request)
            output.set_value(None if request is None else answer(request))

        self.DeclareAbstractOutputPort("plan", lambda: AbstractValue.Make(None), calc)


def _planner_diagram(answer, q_home, objects=1, timeout=0.3):
    builder = DiagramBuilder()
    planner = builder.AddNamedSystem("planner", GraspPlanner(q_home, {"g": 0.08}, num_robot_positions=len(q_home),
                                                             timeout=timeout, objects=objects))
    strategy = builder.AddNamedSystem("strategy", _Answer(answer))
    source = builder.AddNamedSystem("source", TrajectorySource(q_home))
    builder.Connect(planner.GetOutputPort("request"), strategy.get_input_port())
    builder.Connect(strategy.get_output_port(), planner.GetInputPort("plan"))
    builder.Connect(planner.GetOutputPort("mode"), source.GetInputPort("mode"))
    for name in ["estimate"] if objects == 1 else [f"estimate_{i}" for i in range(objects)]:
        builder.ExportInput(planner.GetInputPort(name), name)
    builder.ExportInput(planner.GetInputPort("position_measured"), "position_measured")
    builder.ExportInput(planner.GetInputPort("robot_state"), "robot_state")
    builder.ExportOutput(source.GetOutputPort("position_command"), "position_command")
    builder.ExportOutput(source.GetOutputPort("velocity_command"), "velocity_command")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("position_measured").FixValue(context, q_home)
    diagram.GetInputPort("robot_state").FixValue(context, np.zeros(2 * len(q_home)))
    return diagram, planner, strategy, context


def test_planner_looks_again_then_keeps_each_objects_first_estimate():
    q_home, looks = np.zeros(3), [np.array([0.5, 0.0, 0.0]), np.array([-0.5, 0.0, 0.0])]
    diagram, planner, strategy, context = _planner_diagram(lambda r: PlanFailure("unreachable", "test"), q_home, 2)
    planner_context = planner.GetMyMutableContextFromRoot(context)
    planner.reset(planner_context, q_home, looks)
    seen = PoseEstimate(valid=True, X_WO=RigidTransform([1.0, 0, 0]), quality=1.0)
    missing = PoseEstimate.invalid("no green marker")
    ports = [diagram.GetInputPort(f"estimate_{i}") for i in range(2)]
    ports[0].FixValue(context, seen)
    ports[1].FixValue(context, missing)
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(0.8)  # home 0.2 s, then 0.3 s of looking, then the first look
    assert planner.status(planner_context).mode == Mode.GET_POSE
    np.testing.assert_allclose(diagram.GetOutputPort("position_command").Eval(context), looks[0])
    assert strategy.requests == []  # nothing is planned while an object is missing
    # From the first look only the second object is seen; the first keeps its estimate from before.
    ports[0].FixValue(context, missing)
    ports[1].FixValue(context, PoseEstimate(valid=True, X_WO=RigidTransform([2.0, 0, 0]), quality=1.0))
    simulator.AdvanceTo(1.0)
    assert [[d.X_WO.translation()[0] for d in r.detections] for r in strategy.requests] == [[1.0, 2.0]]
    status = planner.status(planner_context)
    assert status.mode == Mode.FAILED and status.failure.outcome == "unreachable"


def test_planner_fails_with_no_detection_when_every_look_is_spent():
    diagram, planner, strategy, context = _planner_diagram(lambda r: PlanFailure("x", "never"), np.zeros(2),
                                                           timeout=0.2)
    planner_context = planner.GetMyMutableContextFromRoot(context)
    planner.reset(planner_context, np.zeros(2), [np.ones(2)])
    diagram.GetInputPort("estimate").FixValue(context, PoseEstimate.invalid("no yellow marker"))
    Simulator(diagram, context).AdvanceTo(1.0)
    status = planner.status(planner_context)
    assert status.mode == Mode.FAILED and status.failure.outcome == "no_detection"
    assert [mode for mode, _ in status.history].count("look") == 1 and strategy.requests == []


def test_a_plan_is_played_phase_by_phase_and_the_hold_released_only_when_asked():
    q0 = np.zeros(2)
    plan = GraspPlan(("g",), _line(q0, [1, 0], 0.5), _line([1, 0], [1, 1], 0.5), _line([1, 1], [2, 1], 0.5), 0.07,
                     settle_time=0.1, close_time=0.2)
    diagram, planner, strategy, context = _planner_diagram(lambda r: plan, q0)
    planner_context = planner.GetMyMutableContextFromRoot(context)
    planner.reset(planner_context, q0, [])
    diagram.GetInputPort("estimate").FixValue(context, PoseEstimate(valid=True, X_WO=RigidTransform(), quality=1.0))
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(0.5)
    assert planner.status(planner_context).mode == Mode.PRE_GRASP
    assert np.all(diagram.GetOutputPort("velocity_command").Eval(context) >= 0)
    simulator.AdvanceTo(4.0)
    status = planner.status(planner_context)
    modes = [mode for mode, _ in status.history]
    assert status.mode == Mode.DONE and "release_hold" not in modes and modes[-2:] == ["lift", "done"]
    np.testing.assert_allclose(diagram.GetOutputPort("position_command").Eval(context), [2, 1], atol=1e-9)
    assert len(strategy.requests) == 1  # planned once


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
