# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: sticker_book
grasp: side
arm: right
vision_method: homography
taught_at: '2026-12-22T12:22:05+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.88 mm, the taught grasp 1.95 mm from the demonstration
X_OG:
  xyz: [0.07453762467491133, 0.0011603020305208656, -0.004496917739727793]
  rpy_deg: [89.26298720623875, 0.39570549533268445, 179.70173161507526]
  matrix:
  - [-0.9999626015217887, -0.006972605091726765, 0.00511647691381708, 0.07453762467491133]
  - [0.005205617707992715, -0.012826821367646114, 0.999904182508444, 0.0011603020305208656]
  - [-0.006906308858792224, 0.999893422036487, 0.012862638380583009, -0.004496917739727793]
  - [0.0, 0.0, 0.0, 1.0]
