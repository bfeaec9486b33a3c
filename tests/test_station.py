"""The simulated station: PD drivers hold postures, a gripper grasps and lifts, holders let go."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve

from drake_grasp.poses import pose_error
from drake_grasp.scenarios.scenario import load_scenario
from drake_grasp.scenarios.station import build_station


def test_exported_ports(shipped_station):
    station = shipped_station("pr2_tripod")
    inputs = {station.diagram.get_input_port(i).get_name() for i in range(station.diagram.num_input_ports())}
    outputs = {station.diagram.get_output_port(i).get_name() for i in range(station.diagram.num_output_ports())}
    assert inputs == {"pr2.position_command", "pr2.velocity_command", "pr2.acceleration_command",
                      "pr2.right_opening_command", "pr2.left_opening_command", "head.enabled"}
    assert {"head.rgb_image", "head.depth_image", "head.label_image", "head.X_WC", "head.X_WC_frame",
            "head.X_WC_measured", "pr2.position_measured",
            "pr2.right_opening_measured", "body_poses", "query_object"} <= outputs
    layout = station.robots["pr2"]
    assert len(layout.posture_joints) == 17  # torso, head pan/tilt, two 7-DOF arms


@pytest.mark.parametrize("name", ["pr2_tripod", "lwa4d_table", "arm5_bench"])
def test_pd_control_holds_a_commanded_posture(shipped_station, name):
    station = shipped_station(name)
    layout = next(iter(station.robots.values()))
    simulator, context = station.simulator()
    rng = np.random.default_rng(1)
    plant = station.plant
    lower = np.array([plant.GetJointByName(j, layout.model).position_lower_limits()[0] for j in layout.posture_joints])
    upper = np.array([plant.GetJointByName(j, layout.model).position_upper_limits()[0] for j in layout.posture_joints])
    step = np.clip(layout.home + rng.uniform(-0.15, 0.15, layout.home.size), lower, upper) - layout.home
    if name.startswith("pr2"):
        step[layout.posture_joints.index("torso_lift_joint")] = 0.0  # 1.3 cm/s: too slow for this test
    target = layout.home + step
    station.diagram.GetInputPort(f"{layout.name}.position_command").FixValue(context, target)
    simulator.AdvanceTo(2.0)
    measured = station.diagram.GetOutputPort(f"{layout.name}.position_measured").Eval(context)
    assert np.abs(measured - target).max() < 0.01


GRASP_SCENARIO = """
directives:
- add_model: {name: table, file: package://drake_grasp/objects/table.sdf}
- add_weld: {parent: world, child: table::base}
- add_model:
    name: lwa4d
    file: package://drake_grasp/robots/lwa4d.sdf
    default_joint_positions: {arm_2_joint: [0.6], arm_4_joint: [1.2], arm_6_joint: [1.0],
                              arm_gripper_l_finger_joint: [-0.035], arm_gripper_r_finger_joint: [0.035]}
- add_weld: {parent: table::top, child: lwa4d::arm_base_link, X_PC: {translation: [-0.3, 0, 0]}}
- add_model: {name: cube, file: CUBE}
robots:
  lwa4d:
    model: lwa4d
    kp: 800.0
    kd: 80.0
    arms:
      arm:
        joints: [arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, arm_5_joint, arm_6_joint, arm_7_joint]
        tool_frame: arm_gripper_tool_frame
        gripper: gripper
    grippers:
      gripper: {joints: [arm_gripper_l_finger_joint, arm_gripper_r_finger_joint]}
"""

CUBE_SDF = """<?xml version="1.0"?>
<sdf version="1.9"><model name="cube"><link name="body">
  <pose>0.15 0 0.7401 0 0 0</pose>
  <inertial><mass>0.1</mass><inertia><ixx>2.7e-5</ixx><iyy>2.7e-5</iyy><izz>2.7e-5</izz>
  <ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
  <visual name="v"><geometry><box><size>0.04 0.04 0.04</size></box></geometry></visual>
  <collision name="c"><geometry><box><size>0.04 0.04 0.04</size></box></geometry>
  <drake:proximity_properties><drake:mu_dynamic>1.0</drake:mu_dynamic><drake:mu_static>1.0</drake:mu_static>
  </drake:proximity_properties></collision>
</link></model></sdf>
"""


def _solve_ik(station, X_WG: RigidTransform) -> np.ndarray:
    plant = station.plant
    layout = station.robots["lwa4d"]
    ik = InverseKinematics(plant)
    G = plant.GetFrameByName("arm_gripper_tool_frame")
    ik.AddPositionConstraint(G, [0, 0, 0], plant.world_frame(), X_WG.translation() - 1e-4, X_WG.translation() + 1e-4)
    ik.AddOrientationConstraint(G, RotationMatrix(), plant.world_frame(), X_WG.rotation(), 1e-3)
    q0 = plant.GetPositions(plant.CreateDefaultContext())
    ik.prog().SetInitialGuess(ik.q(), q0)
    result = Solve(ik.prog())
    assert result.is_success()
    q = result.GetSolution(ik.q())
    return plant.GetPositionsFromArray(layout.model, q)[layout.position_slices[layout.posture_actuator_indices()]]


def test_a_camera_with_its_shutter_closed_stops_rendering():
    station = build_station(load_scenario("pr2_tripod"))
    simulator, context = station.simulator()
    simulator.AdvanceTo(0.15)
    frame = station.diagram.GetOutputPort("head.depth_image").Eval(context).data
    assert np.isfinite(frame).any() and frame.max() > 0
    station.diagram.GetInputPort("head.enabled").FixValue(context, [0.0])
    simulator.AdvanceTo(0.35)
    blank = station.diagram.GetOutputPort("head.depth_image").Eval(context).data
    assert blank.shape == frame.shape and not np.any(blank)


def test_gripper_closes_on_a_box_and_lifts_it(tmp_path):
    cube = tmp_path / "cube.sdf"
    cube.write_text(CUBE_SDF)
    scenario = load_scenario(tmp_path / "s.yaml", text=GRASP_SCENARIO.replace("CUBE", str(cube)))
    station = build_station(scenario)
    simulator, context = station.simulator()
    plant = station.plant
    plant_context = station.plant_context(context)
    cube_body = plant.GetBodyByName("body", plant.GetModelInstanceByName("cube"))
    p_WO = cube_body.EvalPoseInWorld(plant_context).translation()
    # Approach from above (x_G down), closing along world y.
    R_WG = RotationMatrix(np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]))
    layout = station.robots["lwa4d"]
    q_pre = _solve_ik(station, RigidTransform(R_WG, p_WO + [0, 0, 0.12]))
    q_grasp = _solve_ik(station, RigidTransform(R_WG, p_WO))
    q_lift = _solve_ik(station, RigidTransform(R_WG, p_WO + [0, 0, 0.15]))
    command = station.diagram.GetInputPort("lwa4d.position_command")
    opening = station.diagram.GetInputPort("lwa4d.gripper_opening_command")
    opening.FixValue(context, [0.07])

    def move(q_from, q_to, duration):
        t0 = context.get_time()
        for s in np.linspace(0, 1, 40)[1:]:
            command.FixValue(context, (1 - s) * q_from + s * q_to)
            simulator.AdvanceTo(t0 + s * duration)

    move(layout.home, q_pre, 2.0)
    move(q_pre, q_grasp, 1.5)
    simulator.AdvanceTo(context.get_time() + 0.5)
    opening.FixValue(context, [0.0])
    simulator.AdvanceTo(context.get_time() + 0.8)
    width = station.diagram.GetOutputPort("lwa4d.gripper_opening_measured").Eval(context)[0]
    assert width == pytest.approx(0.04, abs=0.004)  # stopped by the 4 cm cube
    move(q_grasp, q_lift, 1.5)
    simulator.AdvanceTo(context.get_time() + 0.5)
    lifted = cube_body.EvalPoseInWorld(plant_context).translation()
    assert lifted[2] - p_WO[2] > 0.13
    X_WG = plant.GetFrameByName("arm_gripper_tool_frame").CalcPoseInWorld(plant_context)
    assert np.linalg.norm(X_WG.inverse() @ lifted) < 0.02


def test_holder_holds_then_lets_go(shipped_station):
    station = shipped_station("pr2_tripod")
    simulator, context = station.simulator()
    hold = station.holds[0]
    plant_context = station.plant_context(context)
    X_WO_held = hold.holder.CalcPoseInWorld(plant_context) @ hold.X_HO
    simulator.AdvanceTo(0.5)
    X_WO = hold.object.CalcPoseInWorld(plant_context)
    translation, rotation = pose_error(X_WO, X_WO_held)
    assert translation < 1e-3 and rotation < 1e-3
    station.release(context)
    simulator.AdvanceTo(1.0)
    assert hold.object.CalcPoseInWorld(plant_context).translation()[2] < X_WO_held.translation()[2] - 0.01


def test_inverse_dynamics_feedforward_keeps_a_braking_arm_on_its_path():
    """A fast swing of the shoulder: with the commanded acceleration's torques added the arm tracks within a
    few milliradians at 19 rad/s^2; on the PD alone (velocity feedforward only) it lags three times more."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Demultiplexer, TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from drake_grasp.scenarios.scenario import load_scenario
    from drake_grasp.scenarios.station import build_station

    worst = {}
    for feedforward, time_step in ((True, 0.001), (False, 0.001), (True, None)):
        scenario = load_scenario("pr2_tripod")
        scenario.plant_config.time_step = time_step or scenario.plant_config.time_step
        station = build_station(scenario)
        layout = station.robots["pr2"]
        joint = layout.posture_joints.index("r_shoulder_pan_joint")
        goal = layout.home.copy()
        goal[joint] -= 0.8
        trajectory = PiecewisePolynomial.CubicHermite([0.0, 0.5], np.column_stack([layout.home, goal]),
                                                      np.zeros((layout.home.size, 2)))
        builder = DiagramBuilder()
        builder.AddSystem(station.diagram)
        n = layout.home.size
        source = builder.AddSystem(TrajectorySource(trajectory, output_derivative_order=2))
        split = builder.AddSystem(Demultiplexer([n, n, n]))
        builder.Connect(source.get_output_port(), split.get_input_port())
        commands = ["position_command", "velocity_command"] + (["acceleration_command"] if feedforward else [])
        for k, name in enumerate(commands):
            builder.Connect(split.get_output_port(k), station.diagram.GetInputPort(f"pr2.{name}"))
        builder.ExportOutput(station.diagram.GetOutputPort("pr2.position_measured"), "measured")
        diagram = builder.Build()
        simulator = Simulator(diagram)
        context = simulator.get_mutable_context()
        station.initialize(station.diagram.GetMyMutableContextFromRoot(context))
        lag = 0.0
        for t in np.arange(0.01, 0.7, 0.01):
            simulator.AdvanceTo(t)
            measured = diagram.GetOutputPort("measured").Eval(context)
            lag = max(lag, abs(measured[joint] - trajectory.value(min(t, 0.5)).ravel()[joint]))
        worst[feedforward, time_step] = lag
    # At 1 ms the feedforward keeps the arm within 3 mrad of its path, well under half the lag without it; at the
    # scenario's own 2 ms step (docs/measured.md, "The plant's time step") the arm lags about 5 mrad.
    assert worst[True, 0.001] < 0.003 and worst[True, 0.001] < 0.4 * worst[False, 0.001], worst
    assert worst[True, None] < 0.006, worst
