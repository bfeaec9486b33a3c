# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: top
arm: right
vision_method: color-markers
taught_at: '2026-12-22T11:06:45+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.44 mm, the taught grasp 3.02 mm from the demonstration
X_OG:
  xyz: [-0.0028899345335125014, -0.00036446932227731835, -0.0007901119850477281]
  rpy_deg: [37.8033299741551, 89.33586115092557, 38.08817053226528]
  matrix:
  - [0.009122958370876738, -0.005003794726689574, 0.9999458653691691, -0.0028899345335125014]
  - [0.007150272004372602, 0.9999622410022976, 0.004938641506114239, -0.00036446932227731835]
  - [-0.9999328203638611, 0.007104829906168593, 0.009158392390462577, -0.0007901119850477281]
  - [0.0, 0.0, 0.0, 1.0]
