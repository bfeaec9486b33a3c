# PR2-like humanoid facing a tripod that holds the wrench (trained-grasp, general validation).
# World frame: on the floor under the robot's base, x forward, z up.
directives:
- add_model:
    name: floor
    file: package://drake_grasp/objects/floor.sdf
- add_weld: {parent: world, child: floor::base}
- add_model:
    name: pr2
    file: package://drake_grasp/robots/pr2.sdf
    default_joint_positions:
      torso_lift_joint: [0.2]
      head_tilt_joint: [0.6]
      r_shoulder_pan_joint: [-1.3]
      r_shoulder_lift_joint: [0.9]
      r_upper_arm_roll_joint: [-1.0]
      r_elbow_flex_joint: [-2.0]
      r_wrist_flex_joint: [-1.2]
      r_gripper_l_finger_joint: [-0.04]
      r_gripper_r_finger_joint: [0.04]
      l_shoulder_pan_joint: [1.3]
      l_shoulder_lift_joint: [0.9]
      l_upper_arm_roll_joint: [1.0]
      l_elbow_flex_joint: [-2.0]
      l_wrist_flex_joint: [-1.2]
      l_gripper_l_finger_joint: [-0.04]
      l_gripper_r_finger_joint: [0.04]
- add_weld: {parent: world, child: pr2::base_footprint}
- add_model:
    name: tripod
    file: package://drake_grasp/objects/tripod.sdf
    default_joint_positions: {x: [0.0], y: [0.0], z: [0.95], ball: [0.0, 0.0, 1.5708]}
- add_weld:
    parent: world
    child: tripod::base
    X_PC: {translation: [0.75, 0.0, 0.0]}
- add_model:
    name: wrench
    file: package://drake_grasp/objects/wrench.sdf
cameras:
  head:
    width: 640
    height: 480
    focal: !FocalLength {x: 577.3, y: 577.3}  # about 58 deg horizontal field of view
    z_near: 0.4
    z_far: 4.0
    fps: 10.0
    rgb: true
    depth: true
    label: true
    X_PB: {base_frame: pr2::head_camera_optical_frame}
plant_config:
  time_step: 0.002  # s: at 4 ms grasps turn in the gripper (docs/measured.md, "The plant's time step")
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
robots:
  pr2:
    model: pr2
    kp: 3000.0
    kd: 150.0
    encoder_offsets: true  # under realistic sensing every posture joint reads off (perception/sensing.py)
    gains: {torso_lift_joint: [200000.0, 20000.0]}
    arms:
      right:
        joints: [r_shoulder_pan_joint, r_shoulder_lift_joint, r_upper_arm_roll_joint, r_elbow_flex_joint,
                 r_forearm_roll_joint, r_wrist_flex_joint, r_wrist_roll_joint]
        tool_frame: r_gripper_tool_frame
        gripper: right
      left:
        joints: [l_shoulder_pan_joint, l_shoulder_lift_joint, l_upper_arm_roll_joint, l_elbow_flex_joint,
                 l_forearm_roll_joint, l_wrist_flex_joint, l_wrist_roll_joint]
        tool_frame: l_gripper_tool_frame
        gripper: left
    grippers:
      # Closed on a 1 cm part each finger squeezes with about 40 N, so heavy books do not swing.
      right: {joints: [r_gripper_l_finger_joint, r_gripper_r_finger_joint], kp: 8000.0, kd: 80.0}
      left: {joints: [l_gripper_l_finger_joint, l_gripper_r_finger_joint], kp: 8000.0, kd: 80.0}
holds:
# The tripod's clamp holds the wrench 6 cm from its centre, by the yellow end.
- {holder_frame: tripod::grip, object_frame: wrench::body, X_HO: {translation: [0.06, 0.0, 0.0]}}
