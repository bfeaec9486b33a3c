# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: sticker_book
grasp: side
arm: left
vision_method: homography
taught_at: '2026-12-13T12:26:41+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation; vision error at teaching 0.01 mm
X_OG:
  xyz: [0.07471370831996574, 0.0003663958607670512, -0.005965826912545167]
  rpy_deg: [90.44706376146155, -0.19487652941850092, -179.9330925178934]
  matrix:
  - [-0.9999935339759127, 0.003392013064443265, -0.0011942586553704507, 0.07471370831996574]
  - [-0.0011677488370434774, 0.007806621793865843, 0.9999688460241253, 0.0003663958607670512]
  - [0.003401230515396673, 0.9999637747956364, -0.007802610296750082, -0.005965826912545167]
  - [0.0, 0.0, 0.0, 1.0]
