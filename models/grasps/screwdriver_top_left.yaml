# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: screwdriver
grasp: top
arm: left
vision_method: color-markers
taught_at: '2026-12-22T12:22:03+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.73 mm, the taught grasp 1.65 mm from the demonstration
X_OG:
  xyz: [-0.034697450162554204, 0.0002206192676737869, 0.0016108303750590701]
  rpy_deg: [-65.47052199091712, 89.49532961494356, -65.55518592799682]
  matrix:
  - [0.0036449156101757817, 0.0014922677426126337, 0.9999922438335104, -0.034697450162554204]
  - [-0.00801849511222162, 0.9999667811277531, -0.001463002780449421, 0.0002206192676737869]
  - [-0.9999612084107711, -0.008013100397766518, 0.0036567602717901613, 0.0016108303750590701]
  - [0.0, 0.0, 0.0, 1.0]
