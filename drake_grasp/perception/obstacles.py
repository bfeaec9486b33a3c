"""Obstacles from depth: the points a camera's frames see, as an occupancy grid and then as boxes a planner
checks against (the planning scene of a robot that knows nothing of what stands in front of it).

Each frame's valid pixels are deprojected through the camera the robot believes in (its intrinsics and pose),
counted into voxels of a grid over the robot's workspace, and a voxel seen by at least ``min_points`` points
is occupied (isolated flying pixels are not). A caller removes the voxels that are not obstacles (the robot
itself, the objects it is about to grasp: ``keep``). What no frame had in view is not taken as free where it
lies beneath an obstacle (``unseen_below``: what the camera saw stands on something): each obstacle voxel is
extended down through the voxels outside every frame's field of view (:func:`in_view`) to the floor or to the
view, so a tripod whose column leaves the bottom of the view is a column to the floor. (Space in view but hidden
behind something, a shadow, is still free: it is the space beneath a holder's ball head and beside the object,
where the fingers go.) The rest merge greedily into axis-aligned boxes
(runs along x, then rows along y, then slabs along z), far fewer than voxels for the distance queries.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from drake_grasp.perception.camera import CameraModel


@dataclass(frozen=True)
class OccupancyOptions:
    """The grid: ``voxel`` m cubes between ``lower`` and ``upper`` (world frame), every ``stride``-th pixel."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    voxel: float = 0.02
    min_points: int = 4
    stride: int = 2
    unseen_below: bool = False  # the unseen space beneath an obstacle is solid (see the module's docstring)


@dataclass(frozen=True)
class ObstacleBox:
    """An axis-aligned box in the world frame: its centre p_WB and its size (m)."""

    p_WB: np.ndarray
    size: np.ndarray


def view_points(depth: np.ndarray, camera: CameraModel, stride: int = 1) -> np.ndarray:
    """The world points p_W (N x 3) of every ``stride``-th pixel of a depth frame (m; NaN or 0: no return)."""
    rows, cols = np.mgrid[0:depth.shape[0]:stride, 0:depth.shape[1]:stride]
    z = depth[rows, cols]
    valid = np.isfinite(z) & (z > 0)
    uv = np.column_stack([cols[valid], rows[valid]]).astype(float)
    return np.asarray(camera.deproject(uv, z[valid]), float).reshape(-1, 3)


def occupancy(views: Sequence[tuple[np.ndarray, CameraModel]], options: OccupancyOptions) -> np.ndarray:
    """Boolean grid (nx, ny, nz) of the voxels that the frames ``views`` (depth, camera) see occupied."""
    lower, shape = np.asarray(options.lower, float), grid_shape(options)
    counts = np.zeros(int(np.prod(shape)), dtype=np.int32)
    for depth, camera in views:
        p_W = view_points(depth, camera, options.stride)
        index = np.floor((p_W - lower) / options.voxel).astype(int)
        inside = np.all((index >= 0) & (index < shape), axis=1)
        counts += np.bincount(np.ravel_multi_index(index[inside].T, shape), minlength=counts.size).astype(np.int32)
    return (counts >= options.min_points).reshape(shape)


def grid_shape(options: OccupancyOptions) -> tuple[int, int, int]:
    """The grid's voxels along x, y and z."""
    lower, upper = np.asarray(options.lower, float), np.asarray(options.upper, float)
    return tuple(int(n) for n in np.maximum(np.ceil((upper - lower) / options.voxel).astype(int), 1))


def in_view(views: Sequence[tuple[np.ndarray, CameraModel]], options: OccupancyOptions, near: float = 0.2,
            where: np.ndarray | None = None) -> np.ndarray:
    """Boolean grid (nx, ny, nz) of the voxels whose centres some frame of ``views`` had in its field of view
    (in front of the camera by ``near`` m or more, inside its image), whether it saw them or something in front;
    only the voxels ``where`` says (a boolean grid; default all) are looked at, the others are False."""
    shape = grid_shape(options)
    index = np.argwhere(np.ones(shape, bool) if where is None else where)
    p_W = np.asarray(options.lower, float) + (index + 0.5) * options.voxel
    seen = np.zeros(len(p_W), bool)
    for _, camera in views:
        uv, z = camera.project(p_W)
        seen |= (z > near) & (uv[:, 0] >= -0.5) & (uv[:, 0] < camera.width - 0.5) & (uv[:, 1] >= -0.5) & (
            uv[:, 1] < camera.height - 0.5)
    grid = np.zeros(shape, bool)
    grid[tuple(index.T)] = seen
    return grid


def solid_below(obstacles: np.ndarray, viewed: np.ndarray) -> np.ndarray:
    """``obstacles`` (nx, ny, nz; z up) with each obstacle voxel extended down through the voxels no frame had
    in view (``viewed`` False) until one had (or the grid's floor)."""
    solid = obstacles.copy()
    for k in range(solid.shape[2] - 2, -1, -1):
        solid[:, :, k] |= solid[:, :, k + 1] & ~viewed[:, :, k]
    return solid


def voxel_centres(grid: np.ndarray, options: OccupancyOptions) -> tuple[np.ndarray, np.ndarray]:
    """The occupied voxels' indices (M x 3) and their centres p_W (M x 3)."""
    index = np.argwhere(grid)
    return index, np.asarray(options.lower, float) + (index + 0.5) * options.voxel


def merge_boxes(grid: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Cover the occupied voxels of ``grid`` exactly with axis-aligned boxes, greedily: each box a run along
    x grown along y, then along z, while the cells it takes are occupied and not yet covered. Returns (first,
    last) voxel indices of each box, inclusive."""
    free = grid.copy()
    boxes = []
    for start in np.argwhere(grid):
        i, j, k = start
        if not free[i, j, k]:
            continue
        i1 = i
        while i1 + 1 < grid.shape[0] and free[i1 + 1, j, k]:
            i1 += 1
        j1 = j
        while j1 + 1 < grid.shape[1] and free[i:i1 + 1, j1 + 1, k].all():
            j1 += 1
        k1 = k
        while k1 + 1 < grid.shape[2] and free[i:i1 + 1, j:j1 + 1, k1 + 1].all():
            k1 += 1
        free[i:i1 + 1, j:j1 + 1, k:k1 + 1] = False
        boxes.append((np.array([i, j, k]), np.array([i1, j1, k1])))
    return boxes


def obstacle_boxes(views: Sequence[tuple[np.ndarray, CameraModel]], options: OccupancyOptions,
                   keep: Callable[[np.ndarray], np.ndarray] | None = None) -> list[ObstacleBox]:
    """The obstacles the frames ``views`` see, as boxes; ``keep`` (voxel centres p_W, M x 3 -> M booleans)
    says which occupied voxels are obstacles (e.g. not the robot's own links, not the object to grasp)."""
    grid = occupancy(views, options)
    if keep is not None and grid.any():
        index, p_W = voxel_centres(grid, options)
        dropped = index[~np.asarray(keep(p_W), bool)]
        grid[tuple(dropped.T)] = False
    if options.unseen_below and grid.any():
        # Only the columns that hold an obstacle can grow downwards: the field of view is looked up there alone.
        columns = np.broadcast_to(grid.any(axis=2, keepdims=True), grid.shape)
        grid = solid_below(grid, in_view(views, options, where=columns))
    lower = np.asarray(options.lower, float)
    return [ObstacleBox(lower + (first + last + 1) * options.voxel / 2, (last - first + 1) * options.voxel)
            for first, last in merge_boxes(grid)]


@dataclass(frozen=True, eq=False)
class PerceivedWorld:
    """Obstacle boxes seen by a camera and the model instances the robot models (every other model's
    geometry is left out of planning); the planners check them through
    :meth:`~drake_grasp.planning.scene.PlanningScene.use_world`; ``build_s``: the wall time it took to build."""

    boxes: Sequence[ObstacleBox]
    known: frozenset[str]
    build_s: float = 0.0
    info: dict = field(default_factory=dict)
