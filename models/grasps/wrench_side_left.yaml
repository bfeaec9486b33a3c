# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: side
arm: left
vision_method: color-markers
taught_at: '2026-12-22T12:21:59+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.77 mm, the taught grasp 1.79 mm from the demonstration
X_OG:
  xyz: [-0.01949655487083878, -0.00041487841375124044, 0.001669624481394244]
  rpy_deg: [90.075194052651, -0.7693445173486425, -90.37642550571302]
  matrix:
  - [-0.006569224939514761, -0.001224140979630201, -0.9999776731320332, -0.01949655487083878]
  - [-0.9998882716656075, 0.01343551219118712, 0.006552190299786015, -0.00041487841375124044]
  - [0.01342719141362823, 0.9999089901041103, -0.001312265110159033, 0.001669624481394244]
  - [0.0, 0.0, 0.0, 1.0]
