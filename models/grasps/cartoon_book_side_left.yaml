# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: cartoon_book
grasp: side
arm: left
vision_method: homography
taught_at: '2026-12-22T10:02:16+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 2.56 mm, the taught grasp 5.70 mm from the demonstration
X_OG:
  xyz: [0.0720035313531071, -0.0035363830876545942, -0.006009214379106207]
  rpy_deg: [90.81595665103546, -0.08663704006911967, -179.35996888077295]
  matrix:
  - [-0.9999364657801276, 0.0013527793637987625, -0.011190817268714192, 0.0720035313531071]
  - [-0.011170405258204362, 0.014256649344110582, 0.9998359715452568, -0.0035363830876545942]
  - [0.0015121010271640246, 0.9998974537108656, -0.014240632465298154, -0.006009214379106207]
  - [0.0, 0.0, 0.0, 1.0]
