# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: cartoon_book
grasp: side
arm: right
vision_method: homography
taught_at: '2026-12-13T12:26:43+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation; vision error at teaching 0.08 mm
X_OG:
  xyz: [0.06978255351571942, -0.000480499767815673, -0.009965868058566788]
  rpy_deg: [89.77027217213144, 0.3042022696381277, 179.65533316921972]
  matrix:
  - [-0.9999678122964636, -0.005333286777379455, 0.005994199127071649, 0.06978255351571942]
  - [0.006015449952840719, -0.003977485631593993, 0.9999739966468707, -0.000480499767815673]
  - [-0.0053093062531391925, 0.9999778675851785, 0.004009439725159135, -0.009965868058566788]
  - [0.0, 0.0, 0.0, 1.0]
