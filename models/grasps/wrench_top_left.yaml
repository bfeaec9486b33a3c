# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: top
arm: left
vision_method: color-markers
taught_at: '2026-12-22T10:01:59+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 2.71 mm, the taught grasp 4.35 mm from the demonstration
X_OG:
  xyz: [0.0006821829683071102, 0.001109041737601977, 0.004151700012431208]
  rpy_deg: [-100.39470222836742, 88.28470335709626, -100.73954773838908]
  matrix:
  - [-0.005577878202182043, 0.005936523309563089, 0.9999668219324863, 0.0006821829683071102]
  - [-0.029408806301982355, 0.9995488659673121, -0.006098086204202013, 0.001109041737601977]
  - [-0.9995519042984483, -0.029441844956734808, -0.005400775767376802, 0.004151700012431208]
  - [0.0, 0.0, 0.0, 1.0]
