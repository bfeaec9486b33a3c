# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: top
arm: right
vision_method: color-markers
taught_at: '2026-12-22T10:01:57+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 2.42 mm, the taught grasp 4.29 mm from the demonstration
X_OG:
  xyz: [0.002736848177877274, -0.002181577155683259, -0.002482564246567267]
  rpy_deg: [17.299352494625314, 89.51633444692364, 17.392824976398913]
  matrix:
  - [0.00805549391794147, -0.0016415124169237942, 0.9999662066563665, 0.002736848177877274]
  - [0.002523330974832532, 0.9999955021918285, 0.001621233143283869, -0.002181577155683259]
  - [-0.999964370274526, 0.0025101858693163566, 0.008059599765002099, -0.002482564246567267]
  - [0.0, 0.0, 0.0, 1.0]
