"""The planning scene: the planning state of one station, built once per rig and handed to every block that plans.

A :class:`PlanningScene` holds

* ``context``, the *planning context*: a private context of the station diagram in which the planners try
  postures (IK's minimum distance, the trajectory checks); a caller's positions are copied in, never its context;
* ``belief``, a second station context in which a grasp transform composes the world as the robot believes it
  (its joints as measured, the objects at their estimates) and renders hypotheses; what it sends on is the
  plant's positions there (:attr:`~drake_grasp.grasping.targets.GraspTargets.q_plant`), plain data;
* each arm's :class:`~drake_grasp.planning.ik.ArmScene` (its joints, limits, reach and moving geometry);
* the perceived world in use (:meth:`use_world`): obstacle boxes registered in the planning context, every model
  the robot does not know filtered out of its distance queries;
* the surface points of carried objects (:func:`~drake_grasp.planning.world.swept_clearance`).
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Box, CollisionFilterDeclaration, GeometryInstance, GeometrySet, ProximityProperties, Role
from pydrake.math import RigidTransform
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import Context

from drake_grasp.perception.obstacles import PerceivedWorld
from drake_grasp.planning.ik import ArmScene, plant_positions
from drake_grasp.planning.world import surface_points, unknown_models
from drake_grasp.scenarios.station import Station


class PlanningScene:
    """The planning state of ``station`` (see the module's docstring)."""

    def __init__(self, station: Station):
        self.station = station
        self.context: Context = station.diagram.CreateDefaultContext()
        self.plant_context: Context = station.plant_context(self.context)
        self.belief: Context = station.diagram.CreateDefaultContext()
        self._arms: dict[tuple[str, str], ArmScene] = {}
        self._world: PerceivedWorld | None = None
        self._world_boxes: list = []
        self._world_filter = None
        self._surface_points: dict[BodyIndex, np.ndarray] = {}

    def arm(self, robot: str, arm: str) -> ArmScene:
        """``robot``'s ``arm`` in the planning context (made on first use)."""
        if (robot, arm) not in self._arms:
            self._arms[robot, arm] = ArmScene(self.station, self.context, robot, arm)
        return self._arms[robot, arm]

    @property
    def world(self) -> PerceivedWorld | None:
        """The perceived world the planners check (None: the station's own models)."""
        return self._world

    def use_world(self, world: PerceivedWorld | None) -> None:
        """Plan against ``world`` (None: the station's own models): its boxes registered as anchored collision
        geometry in the planning context, every model outside ``world.known`` filtered out of the distance
        queries."""
        if self._world is world:
            return
        station = self.station
        scene_graph, plant = station.scene_graph, station.plant
        scene_graph_context = station.diagram.GetMutableSubsystemContext(scene_graph, self.context)
        source = plant.get_source_id()
        manager = scene_graph.collision_filter_manager(scene_graph_context)
        if self._world_filter is not None:
            manager.RemoveDeclaration(self._world_filter)
            self._world_filter = None
        for geometry in self._world_boxes:
            scene_graph.RemoveGeometry(scene_graph_context, source, geometry)
        self._world_boxes = []
        self._world = world
        if world is None:
            return
        for k, box in enumerate(world.boxes):
            instance = GeometryInstance(RigidTransform(box.p_WB), Box(*box.size), f"perceived_obstacle_{k}")
            instance.set_proximity_properties(ProximityProperties())
            self._world_boxes.append(
                scene_graph.RegisterGeometry(scene_graph_context, source, scene_graph.world_frame_id(), instance))
        unknown = [g for name in unknown_models(station, world.known)
                   for b in plant.GetBodyIndices(plant.GetModelInstanceByName(name))
                   for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))]
        if unknown:
            inspector = scene_graph.get_query_output_port().Eval(scene_graph_context).inspector()
            everything = GeometrySet(inspector.GetAllGeometryIds(Role.kProximity))
            self._world_filter = manager.ApplyTransient(
                CollisionFilterDeclaration().ExcludeBetween(GeometrySet(unknown), everything))

    def surface_points(self, body) -> np.ndarray:
        """Points (N x 3, body frame) on the collision geometry of ``body`` (made on first use)."""
        if body.index() not in self._surface_points:
            self._surface_points[body.index()] = surface_points(self.station, body)
        return self._surface_points[body.index()]

    def believe_robot(self, robot: str, q_robot: np.ndarray) -> None:
        """``robot``'s measured positions (its model's q) into the belief context."""
        self.station.plant.SetPositions(self.station.plant_context(self.belief), self.station.robots[robot].model,
                                        q_robot)

    def believed_positions(self) -> np.ndarray:
        """The plant's positions in the belief context: what :class:`GraspTargets` carries to the planners."""
        return plant_positions(self.station, self.belief)

    def set_positions(self, q_plant: np.ndarray) -> None:
        """The plant's positions ``q_plant`` into the planning context."""
        self.station.plant.SetPositions(self.plant_context, q_plant)
