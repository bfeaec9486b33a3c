# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: top
arm: left
vision_method: color-markers
taught_at: '2026-12-13T12:26:28+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation; vision error at teaching 0.02 mm
X_OG:
  xyz: [0.0002758827590418717, 0.00024990243170119354, -0.00027421663391664696]
  rpy_deg: [80.91182564765704, 89.67660023351107, 80.76453207831997]
  matrix:
  - [0.0009058760216635141, 0.0025682304484818566, 0.9999962917836229, 0.0002758827590418717]
  - [0.005571193495191187, 0.9999811699461963, -0.0025732384412884566, 0.00024990243170119354]
  - [-0.9999840704689612, 0.005573503871002281, 0.0008915508552006099, -0.00027421663391664696]
  - [0.0, 0.0, 0.0, 1.0]
