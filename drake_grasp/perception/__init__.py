"""Perception: camera model, and the pose and grasp detectors that see only images and a calibrated camera."""
