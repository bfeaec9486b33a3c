"""grasp-rectangle: a CNN's 5-D grasp rectangles on RG-D images, deprojected for a low-cost 5-DOF arm streamed over a serial link."""
