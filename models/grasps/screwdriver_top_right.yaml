# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: screwdriver
grasp: top
arm: right
vision_method: color-markers
taught_at: '2026-12-22T12:22:01+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.47 mm, the taught grasp 1.47 mm from the demonstration
X_OG:
  xyz: [-0.034566532356186105, -0.00047951242229460795, 0.001315428484254633]
  rpy_deg: [12.110531243173114, 89.73156256513022, 13.024424142279114]
  matrix:
  - [0.004564571445562482, -0.015952007096054568, 0.99986233960337, -0.034566532356186105]
  - [0.0010558640590389334, 0.9998722755063567, 0.01594734538498233, -0.00047951242229460795]
  - [-0.9999890248590764, 0.0009829259109968703, 0.004580831588948133, 0.001315428484254633]
  - [0.0, 0.0, 0.0, 1.0]
