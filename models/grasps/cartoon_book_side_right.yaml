# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: cartoon_book
grasp: side
arm: right
vision_method: homography
taught_at: '2026-12-22T10:02:14+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 2.43 mm, the taught grasp 4.86 mm from the demonstration
X_OG:
  xyz: [0.06786057038854361, -0.0014412466439745505, -0.014119167294376843]
  rpy_deg: [90.37295492567243, 0.9262948327616404, 179.77484713067867]
  matrix:
  - [-0.9998615985140843, -0.01614014407918109, 0.004034794414149556, 0.06786057038854361]
  - [0.003929135244216859, 0.006572721293280461, 0.9999706801856911, -0.0014412466439745505]
  - [-0.016166190432313664, 0.9998481360106167, -0.006508394809938975, -0.014119167294376843]
  - [0.0, 0.0, 0.0, 1.0]
