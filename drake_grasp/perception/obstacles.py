"""Obstacles from depth: the points a camera's frames see, as an occupancy grid and then as boxes a planner
checks against (the planning scene of a robot that knows nothing of what stands in front of it).

Each frame's valid pixels are deprojected through the camera the robot believes in (its intrinsics and pose),
counted into voxels of a grid over the robot's workspace, and a voxel seen by at least ``min_points`` points
is occupied (isolated flying pixels are not). A caller removes the voxels that are not obstacles (the robot
itself, the objects it is about to grasp: ``keep``). What no frame saw is not taken as free where it lies
beneath an obstacle (``unseen_below``, an elevation map's assumption: a surface seen stands on something): each
obstacle voxel is extended down through the voxels no frame saw through (:func:`observed_free`, the rays from
the camera to the surfaces it hit) to the floor or to space seen free, so a tripod whose ball head the camera
saw is a column to the floor even below the bottom of its view. The rest merge greedily into axis-aligned boxes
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
    lower, upper = np.asarray(options.lower, float), np.asarray(options.upper, float)
    shape = np.maximum(np.ceil((upper - lower) / options.voxel).astype(int), 1)
    counts = np.zeros(int(np.prod(shape)), dtype=np.int32)
    for depth, camera in views:
        p_W = view_points(depth, camera, options.stride)
        index = np.floor((p_W - lower) / options.voxel).astype(int)
        inside = np.all((index >= 0) & (index < shape), axis=1)
        counts += np.bincount(np.ravel_multi_index(index[inside].T, shape), minlength=counts.size).astype(np.int32)
    return (counts >= options.min_points).reshape(shape)


def observed_free(views: Sequence[tuple[np.ndarray, CameraModel]], options: OccupancyOptions,
                  stride: int = 6, near: float = 0.2) -> np.ndarray:
    """Boolean grid (nx, ny, nz) of the voxels some frame of ``views`` saw through: on a ray of a pixel with a
    return (every ``stride``-th), from ``near`` m to one voxel short of the surface it hit. A pixel without a
    return (too far, a dropout, a shadow) tells nothing."""
    lower, upper = np.asarray(options.lower, float), np.asarray(options.upper, float)
    shape = np.maximum(np.ceil((upper - lower) / options.voxel).astype(int), 1)
    free = np.zeros(int(np.prod(shape)), bool)
    for depth, camera in views:
        rows, cols = np.mgrid[stride // 2:depth.shape[0]:stride, stride // 2:depth.shape[1]:stride]
        z = depth[rows, cols]
        valid = np.isfinite(z) & (z > near)
        uv = np.column_stack([cols[valid], rows[valid]]).astype(float)
        p_W = np.asarray(camera.deproject(uv, z[valid]), float).reshape(-1, 3)
        p_WC = camera.X_WC.translation()
        # Points along each ray a voxel apart, from ``near`` of the camera to a voxel before the surface (or the
        # grid's farthest corner).
        lengths = np.linalg.norm(p_W - p_WC, axis=1)
        corners = np.array(np.meshgrid(*zip(lower, upper))).reshape(3, -1).T
        reach = min(float(lengths.max(initial=0.0)), float(np.linalg.norm(corners - p_WC, axis=1).max()))
        steps = np.arange(near, max(reach, near), options.voxel)
        if not len(steps):
            continue
        direction = (p_W - p_WC) / lengths[:, None]
        short = steps[None, :] < (lengths - options.voxel)[:, None]  # (rays, steps)
        ray, step = np.nonzero(short)
        points = p_WC + direction[ray] * steps[step, None]
        index = np.floor((points - lower) / options.voxel).astype(int)
        inside = np.all((index >= 0) & (index < shape), axis=1)
        free[np.ravel_multi_index(index[inside].T, shape)] = True
    return free.reshape(shape)


def solid_below(obstacles: np.ndarray, free: np.ndarray) -> np.ndarray:
    """``obstacles`` (nx, ny, nz; z up) with each obstacle voxel extended down through the voxels not seen
    ``free`` until one was (or the grid's floor)."""
    solid = obstacles.copy()
    for k in range(solid.shape[2] - 2, -1, -1):
        solid[:, :, k] |= solid[:, :, k + 1] & ~free[:, :, k]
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
        grid = solid_below(grid, observed_free(views, options))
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
