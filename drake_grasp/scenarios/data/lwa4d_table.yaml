# Schunk LWA 4D-like 7-DOF arm at its table; the camera looks at the workspace 35 deg above the
# horizontal (pose-class). World frame: on the floor under the table's centre, z up; table top at 0.72.
directives:
- add_model:
    name: floor
    file: package://drake_grasp/objects/floor.sdf
- add_weld: {parent: world, child: floor::base}
- add_model:
    name: table
    file: package://drake_grasp/objects/table.sdf
- add_weld: {parent: world, child: table::base}
- add_model:
    name: lwa4d
    file: package://drake_grasp/robots/lwa4d.sdf
    default_joint_positions:
      arm_2_joint: [0.6]
      arm_4_joint: [1.2]
      arm_6_joint: [1.0]
      arm_gripper_l_finger_joint: [-0.035]
      arm_gripper_r_finger_joint: [0.035]
- add_weld:
    parent: table::top
    child: lwa4d::arm_base_link
    X_PC: {translation: [-0.3, 0.0, 0.0]}
- add_model:
    name: box
    file: package://drake_grasp/objects/box.sdf
    default_free_body_pose:
      body:
        base_frame: table::top
        translation: [0.15, 0.0, 0.021]
        rotation: !Rpy {deg: [0.0, 0.0, 20.0]}
cameras:
  workspace:
    width: 640
    height: 480
    focal: !FocalLength {x: 577.3, y: 577.3}
    z_near: 0.3
    z_far: 3.0
    fps: 10.0
    rgb: true
    depth: true
    label: true
    # 0.9 m from the workspace centre (table::top + [0.15, 0, 0]), 35 deg above the horizontal, from +y.
    X_PB:
      base_frame: table::top
      translation: [0.15, 0.7372, 0.5162]
      rotation: !Rpy {deg: [-125.0, 0.0, 180.0]}
plant_config:
  time_step: 0.001  # s: at 2 ms the placed pen lands farther (docs/measured.md, "The plant's time step")
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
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
