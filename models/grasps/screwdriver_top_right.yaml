# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: screwdriver
grasp: top
arm: right
vision_method: color-markers
taught_at: '2026-12-13T12:26:35+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation; vision error at teaching 0.02 mm
X_OG:
  xyz: [-0.034710871993971756, -0.0002615984474454584, -0.000278887676522209]
  rpy_deg: [12.604266845376767, 89.74137476817191, 13.021301647881781]
  matrix:
  - [0.0043977790913228895, -0.0072807320330337474, 0.9999638245857333, -0.034710871993971756]
  - [0.00101702962206743, 0.999973010000543, 0.007276326078583302, -0.0002615984474454584]
  - [-0.9999898125430138, 0.0009849931559095032, 0.004405065115415457, -0.000278887676522209]
  - [0.0, 0.0, 0.0, 1.0]
