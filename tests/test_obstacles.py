"""Obstacles from depth: the occupancy grid and its cover by boxes."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.obstacles import OccupancyOptions, merge_boxes, obstacle_boxes, occupancy


@pytest.mark.parametrize("seed", range(5))
def test_merged_boxes_cover_the_grid_exactly_and_never_overlap(seed):
    grid = np.random.default_rng(seed).random((9, 7, 5)) < 0.45
    cover = np.zeros(grid.shape, dtype=int)
    boxes = merge_boxes(grid)
    for first, last in boxes:
        assert np.all(first <= last)
        cover[first[0]:last[0] + 1, first[1]:last[1] + 1, first[2]:last[2] + 1] += 1
    assert np.array_equal(cover, grid.astype(int))
    assert len(boxes) < grid.sum()


def test_a_solid_block_is_one_box():
    grid = np.zeros((6, 6, 6), dtype=bool)
    grid[1:4, 2:5, 0:6] = True
    assert [(tuple(first), tuple(last)) for first, last in merge_boxes(grid)] == [((1, 2, 0), (3, 4, 5))]


def _camera_looking_down(height: float) -> CameraModel:
    """A 64x48 camera at (0, 0, height) looking straight down (-z of W)."""
    X_WC = RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0.0, 0.0, height])
    return CameraModel(64, 48, 50.0, 50.0, 31.5, 23.5, X_WC=X_WC)


def test_a_wall_of_depth_becomes_obstacles_where_the_camera_saw_it_and_flying_pixels_do_not():
    camera = _camera_looking_down(1.0)
    depth = np.full((48, 64), np.nan)
    depth[10:30, 20:40] = 0.6  # a slab 0.4 m above the floor
    depth[40, 5] = 0.3  # one flying pixel
    options = OccupancyOptions(lower=(-1.0, -1.0, 0.0), upper=(1.0, 1.0, 1.0), voxel=0.02, min_points=2, stride=1)
    grid = occupancy([(depth, camera)], options)
    assert grid.any()
    boxes = obstacle_boxes([(depth, camera)], options)
    tops = [b.p_WB[2] + b.size[2] / 2 for b in boxes]
    assert all(abs(top - 0.42) < 0.021 for top in tops)  # the slab's voxel layer at z = 0.40-0.42
    assert not any(b.p_WB[2] > 0.6 for b in boxes)  # the flying pixel (at z = 0.7) was seen by one point
    kept = obstacle_boxes([(depth, camera)], options, keep=lambda p_W: p_W[:, 0] > 0.0)
    assert kept and all(b.p_WB[0] - b.size[0] / 2 >= -1e-9 for b in kept)


def test_no_return_is_no_obstacle():
    camera = _camera_looking_down(1.0)
    options = OccupancyOptions(lower=(-1.0, -1.0, 0.0), upper=(1.0, 1.0, 1.0))
    assert obstacle_boxes([(np.zeros((48, 64)), camera), (np.full((48, 64), np.nan), camera)], options) == []
