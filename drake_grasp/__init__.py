"""drake_grasp: three published grasping pipelines on one Drake station."""

__version__ = "0.6.2"
