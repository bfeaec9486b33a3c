# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: sticker_book
grasp: side
arm: left
vision_method: homography
taught_at: '2026-12-22T11:07:01+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.32 mm, the taught grasp 1.63 mm from the demonstration
X_OG:
  xyz: [0.07557279216187084, -0.0007558220035637133, -0.0046777307436346865]
  rpy_deg: [90.51728345742221, 0.0510032513923096, 179.62165661070807]
  matrix:
  - [-0.9999778018470621, -0.0008305031941763989, 0.0066110572198197996, 0.07557279216187084]
  - [0.006603287241408907, 0.00903385785797107, 0.9999373910449643, -0.0007558220035637133]
  - [-0.0008901745484541661, 0.9999588489916204, -0.00902817327186665, -0.0046777307436346865]
  - [0.0, 0.0, 0.0, 1.0]
