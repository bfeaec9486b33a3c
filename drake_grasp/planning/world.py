"""What the planners plan against when the robot models only itself: a :class:`PerceivedWorld`.

By default the planners of :mod:`drake_grasp.planning.ik` and :mod:`drake_grasp.planning.trajectory` check
the station's own models (a table a pipeline knows it works at). A perceived world replaces everything the
robot does not model (``known``: itself, what it stands on, the objects it grasps, placed at their estimates)
with obstacles seen by its camera (:mod:`drake_grasp.perception.obstacles`): in the station's planning context
the boxes are registered as anchored collision geometry and every other model's geometry is filtered out of
the distance queries, so IK's minimum distance and every trajectory check see the boxes and not the models.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from pydrake.geometry import (
    Box,
    CollisionFilterDeclaration,
    GeometryInstance,
    GeometrySet,
    ProximityProperties,
    Role,
)
from pydrake.math import RigidTransform
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Context

from drake_grasp.perception.obstacles import ObstacleBox
from drake_grasp.planning.ik import planning_context, planning_state
from drake_grasp.scenarios.station import Station


@dataclass(frozen=True, eq=False)
class PerceivedWorld:
    """Obstacle boxes seen by a camera and the model instances the robot models (every other model's
    geometry is left out of planning); ``build_s``: the wall time it took to build."""

    boxes: Sequence[ObstacleBox]
    known: frozenset[str]
    build_s: float = 0.0
    info: dict = field(default_factory=dict)


def use_world(station: Station, world: PerceivedWorld | None) -> None:
    """Make ``station``'s planning context plan against ``world`` (None: the station's own models)."""
    state = planning_state(station)
    if state.get("world") is world:
        return
    context = planning_context(station)
    scene_graph, plant = station.scene_graph, station.plant
    scene_graph_context = station.diagram.GetMutableSubsystemContext(scene_graph, context)
    source = plant.get_source_id()
    manager = scene_graph.collision_filter_manager(scene_graph_context)
    if state.get("world_filter") is not None:
        manager.RemoveDeclaration(state.pop("world_filter"))
    for geometry in state.pop("world_boxes", []):
        scene_graph.RemoveGeometry(scene_graph_context, source, geometry)
    state["world"] = world
    if world is None:
        return
    boxes = []
    for k, box in enumerate(world.boxes):
        instance = GeometryInstance(RigidTransform(box.p_WB), Box(*box.size), f"perceived_obstacle_{k}")
        instance.set_proximity_properties(ProximityProperties())
        boxes.append(scene_graph.RegisterGeometry(scene_graph_context, source, scene_graph.world_frame_id(), instance))
    state["world_boxes"] = boxes
    unknown = [g for name in unknown_models(station, world.known)
               for b in plant.GetBodyIndices(plant.GetModelInstanceByName(name))
               for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))]
    if unknown:
        inspector = scene_graph.get_query_output_port().Eval(scene_graph_context).inspector()
        everything = GeometrySet(inspector.GetAllGeometryIds(Role.kProximity))
        state["world_filter"] = manager.ApplyTransient(
            CollisionFilterDeclaration().ExcludeBetween(GeometrySet(unknown), everything))


def unknown_models(station: Station, known: frozenset[str]) -> list[str]:
    """The station's model instances with collision geometry that are not in ``known``."""
    plant = station.plant
    names = [plant.GetModelInstanceName(ModelInstanceIndex(i)) for i in range(plant.num_model_instances())]
    return [name for name in names if name not in known and any(
        plant.GetCollisionGeometriesForBody(plant.get_body(b))
        for b in plant.GetBodyIndices(plant.GetModelInstanceByName(name)))]


def leave_out_of_renders(station: Station, context: Context, models: Sequence[str]) -> None:
    """Remove the geometry of ``models`` from what the cameras render in station context ``context``."""
    plant, scene_graph = station.plant, station.scene_graph
    scene_graph_context = station.diagram.GetMutableSubsystemContext(scene_graph, context)
    for name in models:
        for b in plant.GetBodyIndices(plant.GetModelInstanceByName(name)):
            for geometry in plant.GetVisualGeometriesForBody(plant.get_body(b)):
                scene_graph.RemoveRole(scene_graph_context, plant.get_source_id(), geometry, Role.kPerception)
