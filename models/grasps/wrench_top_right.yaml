# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: top
arm: right
vision_method: color-markers
taught_at: '2026-12-22T12:21:53+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.44 mm, the taught grasp 1.42 mm from the demonstration
X_OG:
  xyz: [0.00033333709199758426, -0.000333562887630545, 0.0013409200046966983]
  rpy_deg: [2.3322100946803035, 89.68430945809334, 3.143726876419837]
  matrix:
  - [0.005501519822998984, -0.014163782985395756, 0.9998845536016542, 0.00033333709199758426]
  - [0.0003021627917365101, 0.9998996634562031, 0.014162334476282552, -0.000333562887630545]
  - [-0.9999848208734389, 0.00022421354426931602, 0.005505247587722701, 0.0013409200046966983]
  - [0.0, 0.0, 0.0, 1.0]
