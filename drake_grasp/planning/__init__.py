"""Arm planning shared by every robot: inverse kinematics, collision-free and Cartesian trajectories."""
