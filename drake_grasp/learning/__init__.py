"""Learned models, their datasets and training (pose-class's MPCNN; grasp-rectangle's networks with its issue)."""
