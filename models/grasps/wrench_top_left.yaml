# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: top
arm: left
vision_method: color-markers
taught_at: '2026-12-22T11:06:47+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.75 mm, the taught grasp 3.68 mm from the demonstration
X_OG:
  xyz: [0.002616613913187611, 0.00017974965102899738, 0.002586537010381841]
  rpy_deg: [-66.81828864237188, 88.48410932402399, -66.77301786989648]
  matrix:
  - [0.010432866261689605, -0.0006632468997698582, 0.9999453562095857, 0.002616613913187611]
  - [-0.02431007679640933, 0.9997040460968313, 0.0009167244825902077, 0.00017974965102899738]
  - [-0.9996500264931312, -0.024318312465593416, 0.01041365503112977, 0.002586537010381841]
  - [0.0, 0.0, 0.0, 1.0]
