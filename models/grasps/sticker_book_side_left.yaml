# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: sticker_book
grasp: side
arm: left
vision_method: homography
taught_at: '2026-12-22T10:02:11+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 2.47 mm, the taught grasp 5.71 mm from the demonstration
X_OG:
  xyz: [0.07699202037332283, -0.0035926529142345735, -0.002034164619595334]
  rpy_deg: [90.95106932558737, -0.0013171577133040187, -179.4848804647833]
  matrix:
  - [-0.9999595851757962, -0.0001262429506055771, -0.008989553813667395, 0.07699202037332283]
  - [-0.00899041081204214, 0.016598064699211004, 0.999821822507227, -0.0035926529142345735]
  - [2.2988738863169802e-05, 0.9998622346658356, -0.01659852886733199, -0.002034164619595334]
  - [0.0, 0.0, 0.0, 1.0]
