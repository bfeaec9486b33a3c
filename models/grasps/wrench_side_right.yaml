# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: side
arm: right
vision_method: color-markers
taught_at: '2026-12-13T12:26:31+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation; vision error at teaching 0.02 mm
X_OG:
  xyz: [-0.02027588904133428, -0.000248574363650778, 0.0002834017762486009]
  rpy_deg: [90.14812727210665, 0.9734943150724152, -89.5421300795403]
  matrix:
  - [0.007990099159091695, -0.002449453342281769, -0.999965078637125, -0.02027588904133428]
  - [-0.9998237358911023, -0.017009924130156895, -0.007947303306533645, -0.000248574363650778]
  - [-0.016989863571777654, 0.9998523204250769, -0.0025849325720595975, 0.0002834017762486009]
  - [0.0, 0.0, 0.0, 1.0]
