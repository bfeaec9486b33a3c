"""Helpers several test modules share (pytest puts this folder on the import path)."""

from drake_grasp.planning.scene import PlanningScene

_planning_scenes: dict = {}


def planning_for(station) -> PlanningScene:
    """One planning scene per station, as a rig builds one for its station."""
    return _planning_scenes.setdefault(id(station), (station, PlanningScene(station)))[1]
