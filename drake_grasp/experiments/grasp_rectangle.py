"""The grasp-rectangle pipeline end to end (low-cost 5-DOF arm, paper 002); one trial is a pure function of
(trial spec, seed).

The bench, the overhead camera 105 cm above it and where objects are presented are named here once; the dataset
generator (:mod:`drake_grasp.experiments.rectangle_dataset`) renders its scenes in the same place.
"""

from __future__ import annotations

SCENARIO, CAMERA, ROBOT, ARM = "arm5_bench", "overhead", "arm5", "arm"
# m in bench::top: where object centres are presented, in front of the arm (its shoulder axis at x = -0.2: a top-down
# grasp at the bench reaches 0.24-0.33 m from it, the elbow within its +-90 deg).
WORKSPACE_B = ((0.05, 0.11), (-0.09, 0.09))
