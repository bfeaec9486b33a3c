# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: side
arm: left
vision_method: color-markers
taught_at: '2026-12-22T11:06:52+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.75 mm, the taught grasp 4.40 mm from the demonstration
X_OG:
  xyz: [-0.02156142514107748, -0.0016338479217663246, 0.0037701350388086386]
  rpy_deg: [90.06105667634561, -0.8351168930984865, -90.80185978193236]
  matrix:
  - [-0.013993149957469628, -0.0008615634354211389, -0.999901719901868, -0.02156142514107748]
  - [-0.9997958593877233, 0.014588500981679905, 0.013979098335402205, -0.0016338479217663246]
  - [0.01457502334238571, 0.9998932109718286, -0.001065526637225205, 0.0037701350388086386]
  - [0.0, 0.0, 0.0, 1.0]
