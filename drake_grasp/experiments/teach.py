"""``drake-grasp teach``: record a taught grasp as the paper does (section V-A, eq. 3).

The object sits on the tripod in front of the arm; the teacher's demonstrated gripper placement
(:mod:`drake_grasp.grasping.demonstrations`) is reached by IK, as a person would jog the arm there; the
system then records X_BO from vision and X_BG from the arm's forward kinematics, and X_OG = X_BO^-1 X_BG.
"""

from __future__ import annotations

from datetime import datetime, timezone

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_grasp.errors import UserError
from drake_grasp.grasping.demonstrations import demonstration
from drake_grasp.grasping.taught import TaughtGrasp
from drake_grasp.grasping.transforms import grasp_pose, taught_relative_grasp
from drake_grasp.experiments.trained_grasp import CAMERA, OBJECT_METHOD, ROBOT, look_at, place_object, trial_rig
from drake_grasp.planning.ik import IkOptions, posture_indices, solve_arm_ik


def teaching_pose(object_name: str, arm: str) -> RigidTransform:
    """Where the object is held while teaching: in front of the arm, tools across the robot, books facing it."""
    sign = -1.0 if arm == "right" else 1.0
    p_WO = [0.55, sign * 0.22, 0.95]
    if object_name.endswith("book"):
        # The cover faces the robot, tilted back 40 deg towards the head camera.
        x_O, z_O = np.array([0.0, sign, 0.0]), np.array([-np.cos(0.7), 0.0, np.sin(0.7)])
        return RigidTransform(RotationMatrix(np.column_stack([x_O, np.cross(z_O, x_O), z_O])), p_WO)
    return RigidTransform(RotationMatrix.MakeZRotation(np.pi / 2), p_WO)


def teach(object_name: str, grasp: str, arm: str) -> TaughtGrasp:
    if object_name not in OBJECT_METHOD:
        raise UserError(f"unknown object '{object_name}' (known: {', '.join(OBJECT_METHOD)})")
    if arm not in ("right", "left"):
        raise UserError(f"--arm must be right or left (got '{arm}')")
    X_OG_demo = demonstration(object_name, grasp)
    rig = trial_rig("tripod", object_name)
    station = rig.station
    context = station.diagram.CreateDefaultContext()
    look_at(station, context, arm)
    X_WO_true = teaching_pose(object_name, arm)
    place_object(station, context, X_WO_true)
    camera = station.camera_model(CAMERA, context)
    images = station.render(CAMERA, context)
    estimate = rig.method.estimator.estimate(images["rgb"], images["depth"], camera)
    if not estimate.valid:
        raise UserError(f"teaching {object_name}: the camera does not see it ({estimate.reason})")
    # The teacher puts the gripper on the real object; the arm gets there by IK.
    options = IkOptions(position_tolerance=5e-4, orientation_tolerance=np.radians(0.5), allow_contact=(object_name,))
    ik = solve_arm_ik(station, context, (ROBOT, arm), grasp_pose(X_WO_true, X_OG_demo), options)
    if not ik.success:
        raise UserError(f"teaching {object_name} {grasp}: the demonstrated grasp is out of the {arm} arm's reach "
                        f"({ik.reason})")
    plant, plant_context = station.plant, station.plant_context(context)
    q = plant.GetPositions(plant_context)
    q[posture_indices(station, ROBOT)] = ik.q
    plant.SetPositions(plant_context, q)
    tool = station.scenario.robots[ROBOT].arms[arm].tool_frame
    X_BG = plant.GetFrameByName(tool).CalcPoseInWorld(plant_context)  # the base B is the world here
    X_OG = taught_relative_grasp(estimate.X_WO, X_BG)
    error_mm = np.linalg.norm(estimate.X_WO.translation() - X_WO_true.translation()) * 1000
    return TaughtGrasp(object_name, grasp, arm, X_OG, OBJECT_METHOD[object_name],
                       datetime.now(timezone.utc).isoformat(timespec="seconds"), ROBOT, "pr2_tripod",
                       f"taught in simulation; vision error at teaching {error_mm:.2f} mm")
