"""Arm planning: IK with arm fallback, collision-free and straight-line trajectories, and their systems."""

import numpy as np
import pytest
from helpers import planning_for
from pydrake.common.value import Value
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder
from pydrake.trajectories import PiecewisePolynomial

from drake_grasp.grasping.targets import GraspTarget, GraspTargets, PlanRequest
from drake_grasp.planning.ik import DISTANCE_SLACK, IkOptions, plant_positions, solve_arm_ik, solve_ik_any_arm
from drake_grasp.planning.motion_systems import MAX_CANDIDATES, IkSolutions, IkSystem, TrajectorySource
from drake_grasp.planning.planner import GraspPlan, Mode, PlannerStatus
from drake_grasp.planning.trajectory import (
    ToolMotionOptions,
    TrajectoryOptions,
    plan_collision_free,
    straight_line_tool_motion,
)
from drake_grasp.poses import angle_between, pose_error

R_FORWARD = RotationMatrix()  # approach along world +x, closing along world y
R_DOWN = RotationMatrix(np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]))  # approach straight down


def _context(station):
    context = station.diagram.CreateDefaultContext()
    station.initialize(context)
    return context


def _set_posture(station, context, robot, q):
    """Put a posture vector into a station context through the robot's layout (independently of the planner)."""
    layout = station.robots[robot]
    plant, plant_context = station.plant, station.plant_context(context)
    q_model = plant.GetPositions(plant_context, layout.model)
    q_model[layout.position_slices[layout.posture_actuator_indices()]] = q
    plant.SetPositions(plant_context, layout.model, q_model)


def _tool_pose(station, context, robot, arm, q):
    _set_posture(station, context, robot, q)
    tool_frame = station.scenario.robots[robot].arms[arm].tool_frame
    frame = station.plant.GetFrameByName(tool_frame, station.robots[robot].model)
    return frame.CalcPoseInWorld(station.plant_context(context))


def _posture_limits(station, robot):
    layout = station.robots[robot]
    joints = [station.plant.GetJointByName(j, layout.model) for j in layout.posture_joints]
    return (np.array([j.position_lower_limits()[0] for j in joints]),
            np.array([j.position_upper_limits()[0] for j in joints]),
            np.array([j.velocity_upper_limits()[0] for j in joints]))


def _arm_entries(station, robot, arm):
    layout = station.robots[robot]
    return [layout.posture_joints.index(j) for j in station.scenario.robots[robot].arms[arm].joints]


def _wrench_position(station, context):
    plant = station.plant
    return plant.GetBodyByName("body", plant.GetModelInstanceByName("wrench")).EvalPoseInWorld(
        station.plant_context(context)).translation()


def test_right_arm_reaches_a_pose_on_its_side(shipped_station):
    station = shipped_station("pr2_tripod")
    context = _context(station)
    X_WG = RigidTransform(R_FORWARD, [0.55, -0.25, 1.0])
    options = IkOptions()
    result = solve_arm_ik(planning_for(station), plant_positions(station, context), ("pr2", "right"), X_WG, options)
    assert result.success and result.arm == "right", result.reason
    translation, rotation = pose_error(_tool_pose(station, _context(station), "pr2", "right", result.q), X_WG)
    assert translation <= options.position_tolerance and rotation <= options.orientation_tolerance
    home = station.robots["pr2"].home
    others = np.setdiff1d(np.arange(home.size), _arm_entries(station, "pr2", "right"))
    np.testing.assert_array_equal(result.q[others], home[others])  # only the right arm moved
    lower, upper, _ = _posture_limits(station, "pr2")
    assert np.all(result.q >= lower) and np.all(result.q <= upper)


def test_pose_on_the_left_falls_back_to_the_left_arm(shipped_station):
    station = shipped_station("pr2_tripod")
    context = _context(station)
    X_WG = RigidTransform(R_FORWARD, [0.45, 0.6, 1.0])
    options = IkOptions()
    result = solve_ik_any_arm(planning_for(station), plant_positions(station, context), "pr2", {"right": X_WG, "left": X_WG}, options, preferred="right")
    assert result.success and result.arm == "left", result.reason
    assert result.attempts > options.restarts + 1  # every try of the right arm came first
    translation, rotation = pose_error(_tool_pose(station, _context(station), "pr2", "left", result.q), X_WG)
    assert translation <= options.position_tolerance and rotation <= options.orientation_tolerance


def test_unreachable_pose_is_a_failure_not_an_exception(shipped_station):
    station = shipped_station("pr2_tripod")
    context = _context(station)
    X_WG = RigidTransform(R_FORWARD, [3.0, 0.0, 1.0])
    result = solve_ik_any_arm(planning_for(station), plant_positions(station, context), "pr2", {"right": X_WG, "left": X_WG}, IkOptions())
    assert not result.success and "reach" in result.reason
    np.testing.assert_array_equal(result.q, station.robots["pr2"].home)


@pytest.mark.parametrize("name, robot, p_WG, orientation", [
    ("lwa4d_table", "lwa4d", [0.15, 0.0, 0.85], "full"),  # 10 cm above the box
    ("arm5_bench", "arm5", [0.08, 0.0, 0.82], "approach"),  # 5 joints: no room for a sixth constraint
    ("arm5_bench", "arm5", [0.08, 0.0, 0.82], "approach_closing"),  # the jaw's direction, approach within 15 deg
])
def test_top_down_pose_in_front_of_the_arm(shipped_station, name, robot, p_WG, orientation):
    station = shipped_station(name)
    X_WG = RigidTransform(R_DOWN, p_WG)
    options = IkOptions(orientation=orientation)
    result = solve_arm_ik(planning_for(station), plant_positions(station, _context(station)), (robot, "arm"), X_WG, options)
    assert result.success, result.reason
    X_WG_found = _tool_pose(station, _context(station), robot, "arm", result.q)
    assert np.linalg.norm(X_WG_found.translation() - p_WG) <= options.position_tolerance
    approach = options.approach_tolerance if orientation == "approach_closing" else options.orientation_tolerance
    assert angle_between(X_WG_found.rotation().col(0), [0, 0, -1]) <= approach
    if orientation == "approach_closing":
        assert angle_between(X_WG_found.rotation().col(1), X_WG.rotation().col(1)) <= options.orientation_tolerance
    if orientation == "full":
        assert pose_error(X_WG_found, X_WG)[1] <= options.orientation_tolerance


def _check_trajectory(station, robot, trajectory, min_distance):
    """Independent check at 500 samples: joint and velocity limits, and every pair with a robot geometry in the
    station's own (unfiltered) distance query kept at min_distance."""
    lower, upper, v_max = _posture_limits(station, robot)
    context = _context(station)
    plant = station.plant
    robot_geometries = {g for b in plant.GetBodyIndices(station.robots[robot].model)
                        for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))}
    velocity = trajectory.MakeDerivative()
    closest = np.inf
    for t in np.linspace(trajectory.start_time(), trajectory.end_time(), 500):
        q = trajectory.value(t)[:, 0]
        assert np.all(q >= lower - 1e-9) and np.all(q <= upper + 1e-9)
        assert np.all(np.abs(velocity.value(t)[:, 0]) <= v_max + 1e-6), (np.abs(velocity.value(t)[:, 0]) / v_max).max()
        _set_posture(station, context, robot, q)
        query_object = station.diagram.GetOutputPort("query_object").Eval(context)
        pairs = query_object.ComputeSignedDistancePairwiseClosestPoints(0.05)
        closest = min([closest] + [p.distance for p in pairs if {p.id_A, p.id_B} & robot_geometries])
    assert closest >= min_distance - 1e-4


def test_home_to_pregrasp_is_collision_free(shipped_station):
    station = shipped_station("pr2_tripod")
    context = _context(station)
    X_WG_pre = RigidTransform(R_FORWARD, _wrench_position(station, context) - [0.12, 0.0, 0.0])
    ik = solve_arm_ik(planning_for(station), plant_positions(station, context), ("pr2", "right"), X_WG_pre, IkOptions())
    assert ik.success, ik.reason
    home = station.robots["pr2"].home
    result = plan_collision_free(planning_for(station), plant_positions(station, context), "pr2", "right", home, ik.q, TrajectoryOptions())
    assert result.success, result.reason
    assert result.min_distance >= 0.005 - 1e-4
    np.testing.assert_allclose(result.trajectory.value(0)[:, 0], home, atol=1e-6)
    np.testing.assert_allclose(result.trajectory.value(result.duration)[:, 0], ik.q, atol=1e-6)
    _check_trajectory(station, "pr2", result.trajectory, 0.005)


def _across_the_column(station, context):
    """Right-arm postures on the tripod column's right and left, low: the straight joint-space line between
    them sweeps the hand through the column."""
    start = solve_arm_ik(planning_for(station), plant_positions(station, context), ("pr2", "right"),
                         RigidTransform(RotationMatrix.MakeZRotation(0.6), [0.72, -0.1, 0.7]), IkOptions())
    goal = solve_arm_ik(planning_for(station), plant_positions(station, context), ("pr2", "right"),
                        RigidTransform(RotationMatrix.MakeZRotation(-0.6), [0.72, 0.1, 0.7]), IkOptions(),
                        q_seed=start.q)
    assert start.success and goal.success
    return start, goal


def test_optimized_path_around_the_tripod_column(shipped_station):
    station = shipped_station("pr2_tripod")
    context = _context(station)
    start, goal = _across_the_column(station, context)
    result = plan_collision_free(planning_for(station), plant_positions(station, context), "pr2", "right", start.q, goal.q, TrajectoryOptions())
    assert result.success and result.method == "kto", result.reason
    np.testing.assert_allclose(result.trajectory.value(result.duration)[:, 0], goal.q, atol=1e-5)
    _check_trajectory(station, "pr2", result.trajectory, 0.005)


def test_via_posture_routes_over_the_column(shipped_station):
    station = shipped_station("pr2_tripod")
    context = _context(station)
    start, goal = _across_the_column(station, context)
    # Well above the tripod (its head is near 0.9 m): a way round the column.
    over = solve_arm_ik(planning_for(station), plant_positions(station, context), ("pr2", "right"), RigidTransform(R_FORWARD, [0.6, 0.0, 1.15]), IkOptions(),
                        q_seed=start.q)
    assert over.success
    calls = []
    result = plan_collision_free(planning_for(station), plant_positions(station, context), "pr2", "right", start.q, goal.q, TrajectoryOptions(),
                                 via=lambda: calls.append(1) or [over.q])
    assert result.success, result.reason
    assert calls == [1] and result.method in ("via", "kto")
    np.testing.assert_allclose(result.trajectory.value(result.duration)[:, 0], goal.q, atol=1e-5)
    _check_trajectory(station, "pr2", result.trajectory, 0.005)


def test_sweep_radii_bound_how_far_the_arm_moves(shipped_station):
    """The dense check's step rests on this bound: no arm point moves further than sweep_radii @ |dq|."""
    station = shipped_station("pr2_tripod")
    context = _context(station)
    scene = planning_for(station).arm("pr2", "right")
    plant, rng = station.plant, np.random.default_rng(3)
    q_plant = plant.GetPositions(station.plant_context(context))
    inspector = scene.query_object().inspector()
    tool = station.scenario.robots["pr2"].arms["right"].tool_frame
    tips = [(plant.GetFrameByName(tool), p) for p in ([0.02, 0.05, 0.01], [0.0, -0.05, -0.01])]
    for _ in range(20):
        q_a = rng.uniform(np.maximum(scene.lower, -3), np.minimum(scene.upper, 3))
        dq = rng.normal(0, 0.3, size=q_a.shape)
        points = []
        for q_arm in (q_a, q_a + dq):
            scene.set_positions(scene.with_arm(q_plant, q_arm))
            points.append([frame.CalcPoseInWorld(scene.plant_context) @ np.array(p) for frame, p in tips])
        moved = max(np.linalg.norm(b - a) for a, b in zip(*points))
        assert moved <= scene.sweep_radii @ np.abs(dq) + 1e-9
    assert inspector is not None and np.all(scene.sweep_radii > 0)


def test_goal_inside_an_obstacle_fails_cleanly(shipped_station):
    station = shipped_station("pr2_tripod")
    context = _context(station)
    X_WG_inside = RigidTransform(R_FORWARD, [0.82, 0.0, 0.85])  # the palm on the tripod's column
    goal = solve_arm_ik(planning_for(station), plant_positions(station, context), ("pr2", "right"), X_WG_inside, IkOptions(min_distance=None))
    assert goal.success, goal.reason
    result = plan_collision_free(planning_for(station), plant_positions(station, context), "pr2", "right", station.robots["pr2"].home, goal.q)
    assert not result.success and result.trajectory is None
    assert result.reason.startswith("goal in collision") and "tripod" in result.reason


def test_straight_approach_and_lift(shipped_station):
    station = shipped_station("lwa4d_table")
    context = _context(station)
    plant = station.plant
    box = plant.GetBodyByName("body", plant.GetModelInstanceByName("box"))
    p_WO = box.EvalPoseInWorld(station.plant_context(context)).translation()
    pre = solve_arm_ik(planning_for(station), plant_positions(station, context), ("lwa4d", "arm"), RigidTransform(R_DOWN, p_WO + [0, 0, 0.12]))
    assert pre.success, pre.reason
    options = ToolMotionOptions(ik=IkOptions(restarts=0, allow_contact=(box,)))
    X_WG_grasp = RigidTransform(R_DOWN, p_WO + [0, 0, 0.015])  # the fingertips 5 mm over the table
    approach = straight_line_tool_motion(planning_for(station), plant_positions(station, context), "lwa4d", "arm", pre.q, X_WG_grasp, 12, options)
    assert approach.success, approach.reason
    assert approach.duration >= 0.10 / options.tool_speed  # 10.5 cm at the tool speed (IK within its tolerance)
    for t in np.linspace(0, approach.duration, 50):  # the tool stays on the vertical line, pointing down
        X_WG = _tool_pose(station, _context(station), "lwa4d", "arm", approach.trajectory.value(t)[:, 0])
        assert np.linalg.norm(X_WG.translation()[:2] - p_WO[:2]) < 0.005
        assert angle_between(X_WG.rotation().col(0), [0, 0, -1]) < np.deg2rad(3)
    q_grasp = approach.trajectory.value(approach.duration)[:, 0]
    translation, rotation = pose_error(_tool_pose(station, _context(station), "lwa4d", "arm", q_grasp), X_WG_grasp)
    assert translation <= 0.002 and rotation <= np.deg2rad(2)
    lift = straight_line_tool_motion(planning_for(station), plant_positions(station, context), "lwa4d", "arm", q_grasp,
                                     RigidTransform(R_DOWN, p_WO + [0, 0, 0.16]), 12, options)
    assert lift.success, lift.reason
    _, _, v_max = _posture_limits(station, "lwa4d")
    velocity = lift.trajectory.MakeDerivative()
    assert all(np.all(np.abs(velocity.value(t)[:, 0]) <= v_max + 1e-6) for t in np.linspace(0, lift.duration, 100))


def test_trajectory_source_plays_the_planners_phase_then_holds(shipped_station):
    station = shipped_station("pr2_tripod")
    home = station.robots["pr2"].home
    q_goal = home.copy()
    q_goal[_arm_entries(station, "pr2", "right")[0]] += 0.5
    result = plan_collision_free(planning_for(station), plant_positions(station, _context(station)), "pr2", "right", home, q_goal)
    assert result.success and result.method == "direct"
    source = TrajectorySource(home)
    context = source.CreateDefaultContext()
    position, velocity = source.GetOutputPort("position_command"), source.GetOutputPort("velocity_command")
    plan = GraspPlan(("right",), result.trajectory, result.trajectory, result.trajectory, 0.08)
    source.GetInputPort("mode").FixValue(context, PlannerStatus(Mode.GET_POSE, 0.0, q_hold=home))
    np.testing.assert_array_equal(position.Eval(context), home)
    source.GetInputPort("mode").FixValue(context, PlannerStatus(Mode.PRE_GRASP, 2.0, plan=plan, q_hold=home))
    context.SetTime(2.0 + result.duration / 2)
    np.testing.assert_allclose(position.Eval(context), (home + q_goal) / 2, atol=1e-9)
    assert np.linalg.norm(velocity.Eval(context)) > 0
    context.SetTime(10.0)
    np.testing.assert_allclose(position.Eval(context), q_goal)
    np.testing.assert_array_equal(velocity.Eval(context), np.zeros(len(home)))


def test_ik_system_solves_each_alternative_in_order_in_its_own_calc(shipped_station):
    station = shipped_station("pr2_tripod")
    builder = DiagramBuilder()
    ik = builder.AddSystem(IkSystem(planning_for(station), "pr2", IkOptions(restarts=1)))
    builder.ExportInput(ik.GetInputPort("targets"), "targets")
    builder.ExportInput(ik.GetInputPort("request"), "request")
    builder.ExportOutput(ik.GetOutputPort("solutions"), "solutions")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("targets").FixValue(context, Value(None))
    diagram.GetInputPort("request").FixValue(context, Value(None))
    assert diagram.GetOutputPort("solutions").Eval(context) is None  # nothing asked, nothing solved
    far, near = RigidTransform(R_FORWARD, [2.0, 0.0, 1.0]), RigidTransform(R_FORWARD, [0.55, -0.25, 1.0])
    home = station.robots["pr2"].home
    targets = GraspTargets(plant_positions(station, _context(station)), [[
        {"right": GraspTarget("right", far, far, "wrench"), "left": GraspTarget("left", far, far, "wrench")},
        {"right": GraspTarget("right", near, near, "wrench"), "left": GraspTarget("left", near, near, "wrench")},
    ]], preferred="right")
    request = PlanRequest([], home, home, None, None, 0.0)
    diagram.GetInputPort("targets").FixValue(context, Value(targets))
    diagram.GetInputPort("request").FixValue(context, Value(request))
    solutions = diagram.GetOutputPort("solutions").Eval(context)
    assert isinstance(solutions, IkSolutions) and len(solutions.targets.objects[0]) == 2
    first, second, *rest = solutions.candidates[0]
    assert first.alternative == 0 and first.target is None and not first.ik.success and "reach" in first.ik.reason
    assert second.alternative == 1 and second.ik.success and second.target.arm == "right"
    # Then the same arm worked back from the grasp and the other arm, at most MAX_CANDIDATES in all.
    assert rest and all(c.alternative == 1 for c in rest) and len(solutions.candidates[0]) <= MAX_CANDIDATES
    assert {c.target.arm for c in rest if c.target is not None} <= {"right", "left"}


def test_arms_moving_together_are_checked_against_each_other(shipped_station):
    from drake_grasp.planning.trajectory import check_arms_trajectory

    station = shipped_station("pr2_tripod")
    context = _context(station)
    home = station.robots["pr2"].home

    def both_to(y_right, y_left):
        q = home.copy()
        for arm, y in (("right", y_right), ("left", y_left)):
            ik = solve_arm_ik(planning_for(station), plant_positions(station, context), ("pr2", arm), RigidTransform(R_FORWARD, [0.45, y, 1.15]),
                              IkOptions(min_distance=None))
            assert ik.success, ik.reason
            rows = _arm_entries(station, "pr2", arm)
            q[rows] = ik.q[rows]
        return PiecewisePolynomial.FirstOrderHold([0.0, 2.0], np.column_stack([home, q]))

    apart, _ = check_arms_trajectory(planning_for(station), plant_positions(station, context), "pr2", ["right", "left"], both_to(-0.3, 0.3), 0.005)
    assert apart >= 0.005
    meeting, pair = check_arms_trajectory(planning_for(station), plant_positions(station, context), "pr2", ["right", "left"], both_to(-0.01, 0.01), 0.005)
    assert meeting < 0.0 and pair.count("pr2::") == 2
    first, _ = check_arms_trajectory(planning_for(station), plant_positions(station, context), "pr2", ["right", "left"],
                                     both_to(-0.01, 0.01), 0.005, stop_short=True)
    assert meeting <= first < 0.005 - DISTANCE_SLACK  # the first sample found short
