# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: side
arm: right
vision_method: color-markers
taught_at: '2026-12-22T12:21:57+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.44 mm, the taught grasp 1.49 mm from the demonstration
X_OG:
  xyz: [-0.019741423132628295, -0.0003078750476398378, 0.0014398321376218458]
  rpy_deg: [89.17075425165339, -0.42540680400897274, -89.76331822541925]
  matrix:
  - [0.004130750637238248, 0.014441772723440872, -0.9998871796856766, -0.019741423132628295]
  - [-0.9999639048528939, 0.007483624420875741, -0.004022978607863292, -0.0003078750476398378]
  - [0.007424681173290277, 0.9998677065322847, 0.014472164431875325, 0.0014398321376218458]
  - [0.0, 0.0, 0.0, 1.0]
