# drake-grasp calibrate: the robot's encoder offsets the hand-eye fit measured (rad, m), for its driver to take off its readings
robot: pr2
encoder_calibration:
  r_shoulder_pan_joint: -0.004022494485930237
  r_shoulder_lift_joint: 0.0035749363456647892
  r_upper_arm_roll_joint: -0.003930110903075508
  r_elbow_flex_joint: 0.0035894249892449116
  r_forearm_roll_joint: 0.004691978951508873
  r_wrist_flex_joint: 0.0004660982519647769
  r_wrist_roll_joint: -3.1037707641989857e-07
  l_shoulder_pan_joint: 0.001339143521961961
  l_shoulder_lift_joint: -0.005688085160754194
  l_upper_arm_roll_joint: 0.004923415546931132
  l_elbow_flex_joint: 0.0028856481170009196
  l_forearm_roll_joint: -0.001654029614714657
  l_wrist_flex_joint: -0.004427783219557922
  l_wrist_roll_joint: -6.630604895891627e-07
  head_pan_joint: -0.0001885783214210507
  head_tilt_joint: -5.976149493612749e-08
