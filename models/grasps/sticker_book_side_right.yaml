# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: sticker_book
grasp: side
arm: right
vision_method: homography
taught_at: '2026-12-22T11:06:59+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.88 mm, the taught grasp 3.48 mm from the demonstration
X_OG:
  xyz: [0.07847708486573628, 0.00011553205451282384, -0.0061886851777235305]
  rpy_deg: [89.52908047539222, 0.7326679239968048, 179.18793372925467]
  matrix:
  - [-0.9998178111166831, -0.01290188885007808, 0.01406719012251787, 0.07847708486573628]
  - [0.014171596908900044, -0.008036955580462034, 0.9998672777854308, 0.00011553205451282384]
  - [-0.012787119100661336, 0.9998844676306846, 0.008218331704646312, -0.0061886851777235305]
  - [0.0, 0.0, 0.0, 1.0]
