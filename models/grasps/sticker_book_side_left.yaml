# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: sticker_book
grasp: side
arm: left
vision_method: homography
taught_at: '2026-12-22T12:22:07+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.34 mm, the taught grasp 1.42 mm from the demonstration
X_OG:
  xyz: [0.07487845553696944, -0.0008558130076689044, -0.004868795051491653]
  rpy_deg: [90.61345968198287, -0.06838749683099159, -179.96736221892803]
  matrix:
  - [-0.9999991254322494, 0.0011874191738068477, -0.0005823834157101913, 0.07487845553696944]
  - [-0.0005696363036781227, 0.01070736484617781, 0.9999425122738469, -0.0008558130076689044]
  - [0.001193586703490749, 0.9999419695031087, -0.010706679084792538, -0.004868795051491653]
  - [0.0, 0.0, 0.0, 1.0]
