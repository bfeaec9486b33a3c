# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: cartoon_book
grasp: side
arm: left
vision_method: homography
taught_at: '2026-12-22T11:07:06+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.46 mm, the taught grasp 1.63 mm from the demonstration
X_OG:
  xyz: [0.07056378539214152, -0.0006762119151600529, -0.008623134336192162]
  rpy_deg: [90.38729254018399, -0.0383227003542529, 179.74385021886178]
  matrix:
  - [-0.999989782946575, 0.0006990544948729966, 0.004466018951558036, 0.07056378539214152]
  - [0.004470641166787904, 0.006756420816431623, 0.9999671815341286, -0.0006762119151600529]
  - [0.0006688572495657869, 0.9999769307841878, -0.006759477007521789, -0.008623134336192162]
  - [0.0, 0.0, 0.0, 1.0]
