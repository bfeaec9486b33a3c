# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: wrench
grasp: side
arm: left
vision_method: color-markers
taught_at: '2026-12-22T10:02:03+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 2.71 mm, the taught grasp 5.61 mm from the demonstration
X_OG:
  xyz: [-0.017900761732770023, 0.0003097387923409415, 0.0051915288184316765]
  rpy_deg: [90.01136368047013, -1.460725242703691, -90.30213138619034]
  matrix:
  - [-0.005271449424399967, -6.390897605473102e-05, -0.9999861037717518, -0.017900761732770023]
  - [-0.9996611350277261, 0.025492394206076786, 0.0052681071288451205, 0.0003097387923409415]
  - [0.025491703278615992, 0.9996750140687148, -0.00019826918630557348, 0.0051915288184316765]
  - [0.0, 0.0, 0.0, 1.0]
