# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: sticker_book
grasp: side
arm: right
vision_method: homography
taught_at: '2026-12-13T12:26:39+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation; vision error at teaching 0.05 mm
X_OG:
  xyz: [0.07466566878729143, -0.0004031905148802058, -0.005965802622717403]
  rpy_deg: [89.7607655509518, 0.32802978171372704, 179.6904036755095]
  matrix:
  - [-0.9999690125913423, -0.005747596623353544, 0.005379497202477681, 0.07466566878729143]
  - [0.005403360363124764, -0.004144420346084336, 0.9999768134695831, -0.0004031905148802058]
  - [-0.005725168458871887, 0.999974894141373, 0.004175348257015283, -0.005965802622717403]
  - [0.0, 0.0, 0.0, 1.0]
