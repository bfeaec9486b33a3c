# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: screwdriver
grasp: top
arm: left
vision_method: color-markers
taught_at: '2026-12-22T10:02:06+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 2.62 mm, the taught grasp 4.33 mm from the demonstration
X_OG:
  xyz: [-0.03449409884063844, 0.0011911261320232999, 0.004131992937482748]
  rpy_deg: [-108.19563540977413, 89.38716174861449, -108.42516957663213]
  matrix:
  - [-0.0033805900731924336, 0.003988940654565507, 0.9999863298881703, -0.03449409884063844]
  - [-0.010147543168309552, 0.9999404193922738, -0.0040230626704758745, 0.0011911261320232999]
  - [-0.9999427978531595, -0.01016100477598748, -0.003339910708093373, 0.004131992937482748]
  - [0.0, 0.0, 0.0, 1.0]
