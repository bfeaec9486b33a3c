# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: cartoon_book
grasp: side
arm: left
vision_method: homography
taught_at: '2026-12-13T12:26:46+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation; vision error at teaching 0.09 mm
X_OG:
  xyz: [0.06980093138137564, 0.0004326918596417109, -0.009965869228934979]
  rpy_deg: [90.43254890972133, -0.21953560443643044, -179.85479261255568]
  matrix:
  - [-0.9999894479243415, 0.0038123556508807724, -0.0025631980730512673, 0.06980093138137564]
  - [-0.002534325692422456, 0.007559017036878202, 0.9999682187223358, 0.0004326918596417109]
  - [0.0038316097472502345, 0.9999641629607673, -0.007549275522683764, -0.009965869228934979]
  - [0.0, 0.0, 0.0, 1.0]
