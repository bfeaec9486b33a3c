# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: cartoon_book
grasp: side
arm: right
vision_method: homography
taught_at: '2026-12-22T11:07:03+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 1.44 mm, the taught grasp 3.65 mm from the demonstration
X_OG:
  xyz: [0.07360720930009398, -0.00013525130142188845, -0.010539773067120924]
  rpy_deg: [89.41670509954055, 0.7403446768008514, 179.17800089339568]
  matrix:
  - [-0.9998136172194976, -0.013065140162017142, 0.014213829005951936, 0.07360720930009398]
  - [0.014344901092882193, -0.009993835353574664, 0.9998471618540306, -0.00013525130142188845]
  - [-0.012921092643388844, 0.9998647035311687, 0.010179390818142049, -0.010539773067120924]
  - [0.0, 0.0, 0.0, 1.0]
