"""Scenario files (YAML in Drake's conventions) and the one station builder every command uses."""

from drake_grasp.control.drivers import ArmDriver, GripperDriver, RobotDriver
from drake_grasp.scenarios.scenario import Hold, Scenario, load_scenario

__all__ = ["ArmDriver", "GripperDriver", "Hold", "RobotDriver", "Scenario", "load_scenario"]
