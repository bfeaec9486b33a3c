# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: side
arm: left
vision_method: color-markers
taught_at: '2026-12-13T12:26:33+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation; vision error at teaching 0.02 mm
X_OG:
  xyz: [-0.0197239754444839, 0.00030549406866791804, -0.00027331785799256477]
  rpy_deg: [89.64549251316438, 0.6146606556075275, -90.30042230772398]
  matrix:
  - [-0.00524303267405291, 0.006130950776560097, -0.9999674604960676, -0.0197239754444839]
  - [-0.9999287115639738, -0.01075973564160121, 0.0051768599493207034, 0.00030549406866791804]
  - [-0.010727646451614713, 0.9999233168255947, 0.006186927356200966, -0.00027331785799256477]
  - [0.0, 0.0, 0.0, 1.0]
