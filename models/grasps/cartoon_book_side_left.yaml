# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: cartoon_book
grasp: side
arm: left
vision_method: homography
taught_at: '2026-12-22T12:22:11+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.48 mm, the taught grasp 1.42 mm from the demonstration
X_OG:
  xyz: [0.06986329901982526, -0.0007705315349404521, -0.00881239661279392]
  rpy_deg: [90.47968096135891, -0.15597056488731928, -179.8444998384756]
  matrix:
  - [-0.9999926119617307, 0.002699369844366698, -0.002736681274562867, 0.06986329901982526]
  - [-0.0027139764184091314, 0.00837927124830997, 0.9999612103203542, -0.0007705315349404521]
  - [0.0027221965313946623, 0.9999612498571083, -0.00837188331583112, -0.00881239661279392]
  - [0.0, 0.0, 0.0, 1.0]
