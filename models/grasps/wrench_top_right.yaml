# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: top
arm: right
vision_method: color-markers
taught_at: '2026-12-13T12:26:26+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation; vision error at teaching 0.02 mm
X_OG:
  xyz: [0.00028992342099256875, -0.0002589374796251826, -0.00028253263490761785]
  rpy_deg: [71.86011143537196, 88.76747481629556, 72.15594308338164]
  matrix:
  - [0.006591240975691256, -0.005230586595648732, 0.999964597626469, 0.00028992342099256875]
  - [0.020475206304549378, 0.9997773804772377, 0.005094645508720424, -0.0002589374796251826]
  - [-0.9997686339694735, 0.020440901397413863, 0.006696870976410508, -0.00028253263490761785]
  - [0.0, 0.0, 0.0, 1.0]
