# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: screwdriver
grasp: top
arm: left
vision_method: color-markers
taught_at: '2026-12-13T12:26:37+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation; vision error at teaching 0.02 mm
X_OG:
  xyz: [-0.03472410063874689, 0.00023299002510819935, -0.0002786978955561588]
  rpy_deg: [-69.30533498788114, 89.50993408218444, -69.33003662180546]
  matrix:
  - [0.0030191318837363896, 0.0004432035152245369, 0.9999953441958178, -0.03472410063874689]
  - [-0.00800258586797497, 0.9999678910009921, -0.00041903037318005677, 0.00023299002510819935]
  - [-0.999963421062038, -0.00800128350154236, 0.0030225817166213624, -0.0002786978955561588]
  - [0.0, 0.0, 0.0, 1.0]
