# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: top
arm: left
vision_method: color-markers
taught_at: '2026-12-22T12:21:55+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.77 mm, the taught grasp 1.71 mm from the demonstration
X_OG:
  xyz: [0.00048123766259522264, 7.935846788261997e-05, 0.001639096214884306]
  rpy_deg: [-87.0102331906445, 88.46086463964309, -87.20189808456158]
  matrix:
  - [0.0013112038109377425, 0.0033627657272909477, 0.9999934862544001, 0.00048123766259522264]
  - [-0.026827725580274055, 0.999634537380648, -0.003326381813305045, 7.935846788261997e-05]
  - [-0.9996392118583359, -0.02682318926678459, 0.0014009399710810393, 0.001639096214884306]
  - [0.0, 0.0, 0.0, 1.0]
