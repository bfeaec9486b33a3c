# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: screwdriver
grasp: top
arm: left
vision_method: color-markers
taught_at: '2026-12-22T11:06:56+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.73 mm, the taught grasp 3.56 mm from the demonstration
X_OG:
  xyz: [-0.03253652319781849, 0.000161458738916462, 0.002561009572009414]
  rpy_deg: [-25.338400480066785, 89.18363317169342, -25.185545413621924]
  matrix:
  - [0.012893331205799153, -0.0026285102000101817, 0.9999134227244607, -0.03253652319781849]
  - [-0.006063168616912249, 0.9999779552018059, 0.002706861048822874, 0.000161458738916462]
  - [-0.9998984948467219, -0.006097544140322598, 0.012877109874360727, 0.002561009572009414]
  - [0.0, 0.0, 0.0, 1.0]
