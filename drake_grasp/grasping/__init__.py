"""Grasping: the trained-grasp transforms (paper sec. V) and the taught-grasp files."""
