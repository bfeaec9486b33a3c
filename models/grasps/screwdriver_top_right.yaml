# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: screwdriver
grasp: top
arm: right
vision_method: color-markers
taught_at: '2026-12-22T11:06:54+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.45 mm, the taught grasp 2.94 mm from the demonstration
X_OG:
  xyz: [-0.037797363550863675, -0.0003103738969756448, -0.0008469019699787358]
  rpy_deg: [41.76612421030073, 89.33894942769183, 42.15732439455973]
  matrix:
  - [0.008552620001498435, -0.006860542169241437, 0.9999398910195822, -0.037797363550863675]
  - [0.007743442315345294, 0.9999469364800915, 0.006794359807139011, -0.0003103738969756448]
  - [-0.9999334436812373, 0.007684867287338967, 0.008605290381916238, -0.0008469019699787358]
  - [0.0, 0.0, 0.0, 1.0]
