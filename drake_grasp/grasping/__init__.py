"""Grasping: grasp transforms, taught grasps (X_OG, paper sec. V), deprojection of grasp rectangles and their labels."""
