"""Readers of the data formats the models learn from: Cornell grasp folders and the pose-class database."""
