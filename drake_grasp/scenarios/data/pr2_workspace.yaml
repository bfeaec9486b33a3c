# The PR2's head camera and the trained-grasp objects as free bodies, for pose-estimation benchmarks:
# a trial moves one object in front of the camera. Three cameras share the head frame and differ only
# in their light (each camera's renderer has its own), so trials can vary the illumination.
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
    name: wrench
    file: package://drake_grasp/objects/wrench.sdf
    default_free_body_pose: {body: {translation: [-2.0, 2.0, 0.5]}}  # parked out of view
- add_model:
    name: screwdriver
    file: package://drake_grasp/objects/screwdriver.sdf
    default_free_body_pose: {body: {translation: [-3.0, 2.0, 0.5]}}  # parked out of view
- add_model:
    name: sticker_book
    file: package://drake_grasp/objects/sticker_book.sdf
    default_free_body_pose: {body: {translation: [-4.0, 2.0, 0.5]}}  # parked out of view
- add_model:
    name: cartoon_book
    file: package://drake_grasp/objects/cartoon_book.sdf
    default_free_body_pose: {body: {translation: [-5.0, 2.0, 0.5]}}  # parked out of view
cameras:
  head:
    width: 640
    height: 480
    focal: !FocalLength {x: 577.3, y: 577.3}
    z_near: 0.4
    z_far: 4.0
    fps: 10.0
    rgb: true
    depth: true
    label: true
    X_PB: {base_frame: pr2::head_camera_optical_frame}
  head_dim:
    width: 640
    height: 480
    focal: !FocalLength {x: 577.3, y: 577.3}
    z_near: 0.4
    z_far: 4.0
    renderer_name: vtk_dim
    renderer_class: !RenderEngineVtkParams
      lights: [{type: directional, frame: camera, intensity: 0.45, direction: [0.3, 0.2, 1.0]}]
    rgb: true
    depth: true
    label: true
    X_PB: {base_frame: pr2::head_camera_optical_frame}
  head_side:
    width: 640
    height: 480
    focal: !FocalLength {x: 577.3, y: 577.3}
    z_near: 0.4
    z_far: 4.0
    renderer_name: vtk_side
    renderer_class: !RenderEngineVtkParams
      lights:
      - {type: directional, frame: world, intensity: 1.1, direction: [0.2, -1.0, -0.6], color: {rgba: [1.0, 0.9, 0.75, 1.0]}}
      - {type: directional, frame: camera, intensity: 0.3, direction: [0.0, 0.0, 1.0]}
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
