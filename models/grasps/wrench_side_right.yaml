# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: side
arm: right
vision_method: color-markers
taught_at: '2026-12-22T11:06:50+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.44 mm, the taught grasp 2.21 mm from the demonstration
X_OG:
  xyz: [-0.02026369962834121, -0.0008833642837902626, -0.0020070862441124784]
  rpy_deg: [89.24776270251648, 0.0840249181413948, -89.65439828520213]
  matrix:
  - [0.006031844760574135, 0.013137246603626194, -0.9998955093410811, -0.02026369962834121]
  - [-0.999980732911599, -0.0013871678771337156, -0.006050584340514799, -0.0008833642837902626]
  - [-0.0014665109496258483, 0.9999127404513631, 0.013128626305842777, -0.0020070862441124784]
  - [0.0, 0.0, 0.0, 1.0]
