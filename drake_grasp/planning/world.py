"""What the planners plan against when the robot models only itself: a perceived world's helpers.

By default the planners of :mod:`drake_grasp.planning.ik` and :mod:`drake_grasp.planning.trajectory` check
the station's own models (a table a pipeline knows it works at). A
:class:`~drake_grasp.perception.obstacles.PerceivedWorld` replaces everything the robot does not model
(``known``: itself, what it stands on, the objects it grasps, placed at their estimates) with obstacles seen by
its camera: :meth:`~drake_grasp.planning.scene.PlanningScene.use_world` registers the boxes in the planning
context as anchored collision geometry and filters every other model's geometry out of the distance queries,
so IK's minimum distance and every trajectory check see the boxes and not the models. Here: the models the
robot does not know, leaving them out of renders, and how near the boxes come to a carried object.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from pydrake.geometry import (
    Box,
    Capsule,
    Convex,
    Cylinder,
    Ellipsoid,
    Mesh,
    Role,
    Shape,
    Sphere,
)
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Context

from drake_grasp.scenarios.station import Station

if TYPE_CHECKING:
    from drake_grasp.planning.scene import PlanningScene


SURFACE_SPACING = 0.01  # m between the points swept_clearance puts on a carried object's collision geometry


def swept_clearance(planning: PlanningScene, q_plant: np.ndarray, instance: str, sweeps: Sequence[np.ndarray],
                    reach: float = 0.05) -> list[np.ndarray]:
    """How near the world in use (:meth:`PlanningScene.use_world`) comes to model ``instance`` (one body: an object
    the hand carries) along each of ``sweeps``: arrays (N x 3, m, world frame) of displacements from where the
    object is at the plant's positions ``q_plant``; per sweep, per displacement, the signed distance (m) from its collision geometry (points
    SURFACE_SPACING apart on it) to the nearest obstacle box, ``reach`` where none is nearer. Without a
    perceived world, nothing is near."""
    world = planning.world
    plant = planning.station.plant
    body = plant.get_body(plant.GetBodyIndices(plant.GetModelInstanceByName(instance))[0])
    planning.set_positions(q_plant)
    p_WP = plant.EvalBodyPoseInWorld(planning.plant_context, body) @ planning.surface_points(body).T
    boxes = list(world.boxes) if world is not None else []
    p_WC = np.array([b.p_WB for b in boxes]).reshape(-1, 3)
    half = np.array([b.size for b in boxes]).reshape(-1, 3) / 2
    relative = p_WP.T[:, None, :] - p_WC[None]  # from each box's centre to each point
    clearances = []
    for displacements in sweeps:
        # Only the (point, box) pairs that come within reach somewhere: the point's sweep's bounding box
        # against the box grown by reach.
        lower, upper = displacements.min(axis=0), displacements.max(axis=0)
        points, near = np.nonzero(np.all((relative + upper > -half - reach) & (relative + lower < half + reach), axis=2))
        if not len(points):
            clearances.append(np.full(len(displacements), reach))
            continue
        # Per displacement and pair: the point's signed distance to the axis-aligned box.
        q = np.abs(relative[points, near][None] + displacements[:, None, :]) - half[near][None]
        distance = np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)
        clearances.append(np.minimum(distance.min(axis=1), reach))
    return clearances


def surface_points(station: Station, body) -> np.ndarray:
    """Points (N x 3, body frame) about SURFACE_SPACING apart on the collision geometry of ``body`` (a convex
    mesh by its hull's vertices)."""
    inspector = station.scene_graph.model_inspector()
    points = [inspector.GetPoseInFrame(g) @ _shape_points(inspector.GetShape(g), SURFACE_SPACING).T
              for g in station.plant.GetCollisionGeometriesForBody(body)]
    return np.hstack(points).T if points else np.zeros((0, 3))


def _shape_points(shape: Shape, spacing: float) -> np.ndarray:
    """Points (N x 3, the shape's frame) about ``spacing`` apart on ``shape``'s surface."""
    if isinstance(shape, Sphere):
        return shape.radius() * _sphere_points(4 * np.pi * shape.radius() ** 2 / spacing ** 2)
    if isinstance(shape, Ellipsoid):
        return np.array([shape.a(), shape.b(), shape.c()]) * _sphere_points(
            4 * np.pi * max(shape.a(), shape.b(), shape.c()) ** 2 / spacing ** 2)
    if isinstance(shape, Box):
        half = np.array(shape.size()) / 2
        axes = [np.linspace(-h, h, max(2, int(np.ceil(2 * h / spacing)) + 1)) for h in half]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        return grid[np.any(np.isclose(np.abs(grid), half), axis=1)]
    if isinstance(shape, (Cylinder, Capsule)):
        r, half = shape.radius(), shape.length() / 2
        ring = np.linspace(0.0, 2 * np.pi, max(6, int(np.ceil(2 * np.pi * r / spacing))), endpoint=False)
        circle = np.column_stack([r * np.cos(ring), r * np.sin(ring)])
        zs = np.linspace(-half, half, max(2, int(np.ceil(2 * half / spacing)) + 1))
        side = np.array([(x, y, z) for z in zs for x, y in circle])
        if isinstance(shape, Capsule):
            cap = r * _sphere_points(4 * np.pi * r ** 2 / spacing ** 2)
            return np.vstack([side, cap[cap[:, 2] > 0] + [0, 0, half], cap[cap[:, 2] < 0] - [0, 0, half]])
        disc = np.array([(x, y) for k in np.linspace(0.0, 1.0, max(2, int(np.ceil(r / spacing)) + 1))
                         for x, y in k * circle])
        return np.vstack([side, np.column_stack([disc, np.full(len(disc), half)]),
                          np.column_stack([disc, np.full(len(disc), -half)])])
    if isinstance(shape, (Mesh, Convex)):
        hull = shape.GetConvexHull()
        return np.array([hull.vertex(i) for i in range(hull.num_vertices())])
    raise NotImplementedError(f"no surface points for a {type(shape).__name__}")


def _sphere_points(count: float) -> np.ndarray:
    """About ``count`` (at least 8) nearly evenly spread unit vectors (a Fibonacci sphere)."""
    n = max(8, int(np.ceil(count)))
    z = 1.0 - (2 * np.arange(n) + 1) / n
    angle = np.pi * (3.0 - np.sqrt(5.0)) * np.arange(n)
    return np.column_stack([np.sqrt(1 - z ** 2) * np.cos(angle), np.sqrt(1 - z ** 2) * np.sin(angle), z])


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
