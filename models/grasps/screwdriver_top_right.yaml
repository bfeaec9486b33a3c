# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: screwdriver
grasp: top
arm: right
vision_method: color-markers
taught_at: '2026-12-22T10:02:04+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 2.54 mm, the taught grasp 4.50 mm from the demonstration
X_OG:
  xyz: [-0.03221270784085614, -0.002451972638909979, -0.0025361370402143197]
  rpy_deg: [23.41182437516863, 89.55121580759426, 23.613029850561208]
  matrix:
  - [0.007176864267322153, -0.003522858949787001, 0.9999680405313505, -0.03221270784085614]
  - [0.0031374387382921394, 0.9999889517257167, 0.0035004149277043707, -0.002451972638909979]
  - [-0.99996932407822, 0.0031122164646014815, 0.00718783772949572, -0.0025361370402143197]
  - [0.0, 0.0, 0.0, 1.0]
