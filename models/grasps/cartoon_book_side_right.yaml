# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: cartoon_book
grasp: side
arm: right
vision_method: homography
taught_at: '2026-12-22T12:22:09+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.44 mm, the taught grasp 1.52 mm from the demonstration
X_OG:
  xyz: [0.06965973178453597, 0.0009026881972894257, -0.008822446162257589]
  rpy_deg: [89.15055852077471, 0.4011082058992955, 179.68899657505065]
  matrix:
  - [-0.9999607641098813, -0.007080199451985617, 0.005323628133310765, 0.06965973178453597]
  - [0.00542787408486173, -0.014786793981983917, 0.9998759367574822, 0.0009026881972894257]
  - [-0.007000601667040168, 0.999865601718278, 0.014824644240080908, -0.008822446162257589]
  - [0.0, 0.0, 0.0, 1.0]
