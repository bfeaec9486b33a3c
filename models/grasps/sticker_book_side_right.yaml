# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).
# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).
schema: drake_grasp/taught_grasp
version: 1
object: sticker_book
grasp: side
arm: right
vision_method: homography
taught_at: '2026-12-22T10:02:09+00:00'
robot: pr2
scenario: pr2_tripod
note: taught in simulation, realistic sensing (teaching session 0); vision error at
  teaching 2.77 mm, the taught grasp 4.57 mm from the demonstration
X_OG:
  xyz: [0.07275116041945653, -0.0011489304593133318, -0.009805944392175331]
  rpy_deg: [90.4876003560413, 0.9165231024959979, 179.7795508072915]
  matrix:
  - [-0.9998646602693295, -0.0159622228065623, 0.003983539578200595, 0.07275116041945653]
  - [0.0038470625014878725, 0.008571607895082786, 0.9999558628500572, -0.0011489304593133318]
  - [-0.015995663618839674, 0.999835854018632, -0.008509040147179627, -0.009805944392175331]
  - [0.0, 0.0, 0.0, 1.0]
