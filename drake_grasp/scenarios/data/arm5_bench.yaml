# Low-cost 5-DOF arm at its bench with a Kinect-class camera 105 cm above, looking down
# (grasp-rectangle). World frame: on the floor under the bench's centre, z up; bench top at 0.75.
directives:
- add_model:
    name: floor
    file: package://drake_grasp/objects/floor.sdf
- add_weld: {parent: world, child: floor::base}
- add_model:
    name: bench
    file: package://drake_grasp/objects/bench.sdf
- add_weld: {parent: world, child: bench::base}
- add_model:
    name: arm5
    file: package://drake_grasp/robots/arm5.sdf
    default_joint_positions:
      shoulder_joint: [-0.3]
      elbow_joint: [1.4]
      wrist_pitch_joint: [1.2]
      arm_gripper_l_finger_joint: [-0.02]
      arm_gripper_r_finger_joint: [0.02]
- add_weld:
    parent: bench::top
    child: arm5::base_link
    X_PC: {translation: [-0.2, 0.0, 0.0]}
- add_model:
    name: glue_stick
    file: package://drake_grasp/objects/glue_stick.sdf
    default_free_body_pose:
      body:
        base_frame: bench::top
        translation: [0.02, 0.05, 0.013]
        rotation: !Rpy {deg: [0.0, 90.0, 30.0]}
cameras:
  overhead:
    width: 640
    height: 480
    focal: !FocalLength {x: 577.3, y: 577.3}
    z_near: 0.4
    z_far: 2.5
    fps: 10.0
    rgb: true
    depth: true
    label: true
    X_PB:
      base_frame: bench::top
      translation: [0.0, 0.0, 1.05]
      rotation: !Rpy {deg: [180.0, 0.0, -90.0]}
plant_config:
  time_step: 0.002  # s: at 3-5 ms small objects slip out of the grasp (docs/measured.md, "The plant's time step")
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
robots:
  arm5:
    model: arm5
    kp: 20.0
    kd: 1.0
    arms:
      arm:
        joints: [base_yaw_joint, shoulder_joint, elbow_joint, wrist_pitch_joint, wrist_roll_joint]
        tool_frame: arm_gripper_tool_frame
        gripper: gripper
    grippers:
      gripper: {joints: [arm_gripper_l_finger_joint, arm_gripper_r_finger_joint], kp: 300.0, kd: 5.0}
