# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: side
arm: right
vision_method: color-markers
taught_at: '2026-12-22T10:02:01+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 2.42 mm, the taught grasp 8.34 mm from the demonstration
X_OG:
  xyz: [-0.011798445600387371, -0.0013203655393438706, -0.0007433112697051252]
  rpy_deg: [89.72867584469215, -0.38907678145001623, -88.78790437635216]
  matrix:
  - [0.02115299384767987, 0.004590778923597731, -0.9997657103542584, -0.011798445600387371]
  - [-0.9997531887166423, 0.006889195033150932, -0.02112109473256536, -0.0013203655393438706]
  - [0.006790618689545677, 0.9999657312831626, 0.004735372967711726, -0.0007433112697051252]
  - [0.0, 0.0, 0.0, 1.0]
