"""The robot models against the published kinematics (shared/ROBOTS.md), and the assets' integrity."""

import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from drake_grasp.assets.build import write_all
from drake_grasp.paths import sdf_root
from drake_grasp.scenarios.scenario import package_map

PI = math.pi
# joint -> (lower, upper, velocity); None bounds: continuous
PR2_RIGHT = {
    "r_shoulder_pan_joint": (-2.2854, 0.7146, 2.088),
    "r_shoulder_lift_joint": (-0.5236, 1.3963, 2.082),
    "r_upper_arm_roll_joint": (-3.9, 0.8, 3.27),
    "r_elbow_flex_joint": (-2.3213, 0.0, 3.3),
    "r_forearm_roll_joint": (None, None, 3.6),
    "r_wrist_flex_joint": (-2.094, 0.0, 3.078),
    "r_wrist_roll_joint": (None, None, 3.6),
}
PR2_LEFT = {k.replace("r_", "l_", 1): v for k, v in PR2_RIGHT.items()}
PR2_LEFT["l_shoulder_pan_joint"] = (-0.7146, 2.2854, 2.088)
PR2_LEFT["l_upper_arm_roll_joint"] = (-0.8, 3.9, 3.27)
PR2_OTHER = {
    "torso_lift_joint": (0.0, 0.31, 0.013),
    "head_pan_joint": (-3.007, 3.007, None),
    "head_tilt_joint": (-0.471, 1.396, None),
    "r_gripper_l_finger_joint": (-0.045, 0.0, 0.2),
    "r_gripper_r_finger_joint": (0.0, 0.045, 0.2),
    "l_gripper_l_finger_joint": (-0.045, 0.0, 0.2),
    "l_gripper_r_finger_joint": (0.0, 0.045, 0.2),
}
LWA4D = {f"arm_{i}_joint": (-lim, lim, vel) for i, (lim, vel) in enumerate(
    [(PI - 0.02, 0.436), (2.12, 0.436), (PI - 0.02, 0.419), (2.16, 0.419), (PI - 0.02, 0.436), (2.07, 1.257),
     (2.94, 1.257)], start=1)}
LWA4D |= {"arm_gripper_l_finger_joint": (-0.038, 0.0, None), "arm_gripper_r_finger_joint": (0.0, 0.038, None)}
ARM5 = {f"{j}_joint": (-PI / 2, PI / 2, None) for j in ["base_yaw", "shoulder", "elbow", "wrist_pitch", "wrist_roll"]}
ARM5 |= {"arm_gripper_l_finger_joint": (-0.021, -0.005, None), "arm_gripper_r_finger_joint": (0.005, 0.021, None)}

ROBOTS = {
    "pr2": ("base_link", PR2_OTHER | PR2_RIGHT | PR2_LEFT),
    "lwa4d": ("arm_base_link", LWA4D),
    "arm5": ("base_link", ARM5),
}


def _plant(name: str, base: str) -> tuple[MultibodyPlant, object]:
    plant = MultibodyPlant(0.001)
    (model,) = Parser(plant).AddModels(str(sdf_root() / "robots" / f"{name}.sdf"))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base, model))
    plant.Finalize()
    return plant, model


@pytest.mark.parametrize("name", ROBOTS)
def test_joints_match_published_kinematics(name):
    base, expected = ROBOTS[name]
    plant, model = _plant(name, base)
    joints = {plant.get_joint(i).name(): plant.get_joint(i) for i in plant.GetJointIndices(model)
              if plant.get_joint(i).num_positions() == 1}
    assert set(joints) == set(expected)
    assert plant.num_positions() == len(expected) and plant.num_actuators() == len(expected)
    for joint_name, (lower, upper, velocity) in expected.items():
        joint = joints[joint_name]
        if lower is None:
            assert np.isinf(joint.position_lower_limits()[0]) and np.isinf(joint.position_upper_limits()[0])
        else:
            assert joint.position_lower_limits()[0] == pytest.approx(lower, abs=1e-9), joint_name
            assert joint.position_upper_limits()[0] == pytest.approx(upper, abs=1e-9), joint_name
        if velocity is not None:
            assert joint.velocity_upper_limits()[0] == pytest.approx(velocity), joint_name


def _distance(plant, a: str, b: str, q: dict[str, float] | None = None) -> float:
    context = plant.CreateDefaultContext()
    for joint, value in (q or {}).items():
        plant.GetJointByName(joint).set_angle(context, value)
    pa = plant.GetFrameByName(a).CalcPoseInWorld(context).translation()
    pb = plant.GetFrameByName(b).CalcPoseInWorld(context).translation()
    return float(np.linalg.norm(pb - pa))


def test_pr2_forward_kinematics():
    plant, _ = _plant("pr2", "base_link")
    for side in "rl":
        assert _distance(plant, f"{side}_shoulder_lift_link", f"{side}_gripper_tool_frame") == pytest.approx(0.901, abs=1e-9)
    # Bent elbow: shoulder-lift axis, elbow and wrist form a triangle with sides 0.4 and 0.321.
    d = _distance(plant, "r_shoulder_lift_link", "r_wrist_flex_link", {"r_elbow_flex_joint": -PI / 2})
    assert d == pytest.approx(math.hypot(0.4, 0.321), abs=1e-9)
    context = plant.CreateDefaultContext()
    p_pan = plant.GetFrameByName("r_shoulder_pan_link").CalcPoseInWorld(context).translation()
    # base_link is 0.051 above the footprint; the shoulder pan axis about (-0.05, -0.188, 0.791) above it.
    assert p_pan + [0, 0, 0.051] == pytest.approx([-0.05, -0.188, 0.790675], abs=1e-6)


def test_lwa4d_and_arm5_reach():
    plant, _ = _plant("lwa4d", "arm_base_link")
    assert _distance(plant, "arm_2_link", "arm_ee_link") == pytest.approx(0.7334, abs=1e-9)
    plant, _ = _plant("arm5", "base_link")
    assert _distance(plant, "upper_arm_link", "wrist_link") == pytest.approx(0.333, abs=1e-9)


@pytest.mark.parametrize("name, base, prefix", [("pr2", "base_link", "r"), ("lwa4d", "arm_base_link", "arm"),
                                                ("arm5", "base_link", "arm")])
def test_gripper_convention(name, base, prefix):
    """Fingers close along the tool frame's y axis; opening = q1 - q0 (Drake's WSG convention)."""
    plant, _ = _plant(name, base)
    context = plant.CreateDefaultContext()
    l_joint = plant.GetJointByName(f"{prefix}_gripper_l_finger_joint")
    r_joint = plant.GetJointByName(f"{prefix}_gripper_r_finger_joint")
    l_joint.set_translation(context, -0.01)
    r_joint.set_translation(context, 0.01)
    X_WG = plant.GetFrameByName(f"{prefix}_gripper_tool_frame").CalcPoseInWorld(context)
    p_Gl = X_WG.inverse() @ plant.GetFrameByName(f"{prefix}_gripper_l_finger_link").CalcPoseInWorld(context).translation()
    p_Gr = X_WG.inverse() @ plant.GetFrameByName(f"{prefix}_gripper_r_finger_link").CalcPoseInWorld(context).translation()
    assert p_Gl[1] - p_Gr[1] == pytest.approx(0.02)
    assert p_Gl[[0, 2]] == pytest.approx(p_Gr[[0, 2]])


def test_every_model_parses_with_positive_masses():
    for path in sorted(sdf_root().rglob("*.sdf")):
        plant = MultibodyPlant(0.001)
        parser = Parser(plant)
        parser.package_map().AddMap(package_map())
        (model,) = parser.AddModels(str(path))
        for index in plant.GetBodyIndices(model):
            assert plant.get_body(index).default_mass() > 0, f"{path.name}: {plant.get_body(index).name()}"


def test_committed_assets_match_their_generator(tmp_path: Path):
    """Every generated file is committed as its generator writes it: text byte for byte; images pixel for
    pixel, but for OpenCV's antialiasing and cubic resampling, which round differently on different CPUs (one
    grey level, on a few pixels)."""
    import cv2

    written = write_all(tmp_path)
    assert written
    for path in written:
        committed = sdf_root() / path.relative_to(tmp_path)
        assert committed.is_file(), f"{committed} is not committed: run `make assets`"
        if path.suffix == ".png":
            ours, theirs = cv2.imread(str(committed), cv2.IMREAD_UNCHANGED), cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
            assert ours.shape == theirs.shape, f"{committed} is stale: run `make assets`"
            off = np.abs(ours.astype(int) - theirs.astype(int))
            assert off.max() <= 1 and np.mean(off > 0) < 1e-4, f"{committed} is stale: run `make assets`"
        else:
            assert committed.read_bytes() == path.read_bytes(), f"{committed} is stale: run `make assets`"
