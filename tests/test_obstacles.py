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


def _camera_looking_forward(height: float) -> CameraModel:
    """A 64x48 camera at (0, 0, height) looking along +x of W, level (its view ends 25 deg below the horizon)."""
    R_WC = RotationMatrix(np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]))
    return CameraModel(64, 48, 50.0, 50.0, 31.5, 23.5, X_WC=RigidTransform(R_WC, [0.0, 0.0, height]))


def test_what_the_camera_did_not_see_beneath_an_obstacle_is_solid():
    """A post's top seen at the bottom of a level camera's view: with ``unseen_below`` it stands to the floor,
    through the space below the view; beneath a surface the camera had in view (its shadow) nothing is added."""
    from drake_grasp.perception.obstacles import in_view, solid_below

    camera = _camera_looking_forward(1.0)
    options = OccupancyOptions(lower=(0.0, -0.5, 0.0), upper=(1.0, 0.5, 1.2), voxel=0.05, min_points=1, stride=1,
                               unseen_below=True)
    viewed = in_view([(None, camera)], options)
    assert viewed[19, 10, 23] and not viewed[19, 10, 2]  # far and high in view, far and low below it
    post = np.zeros(viewed.shape, bool)
    post[12, 10, 12] = True  # at x 0.6 m, 0.4 m down: just inside the bottom of the view
    post[12, 10, 20] = True  # higher up, with the viewed space beneath it
    solid = solid_below(post, viewed)
    column = np.nonzero(solid[12, 10])[0]
    assert set(range(0, 13)) <= set(column) and 20 in column
    assert not solid[12, 10, 13:20].any()  # in view beneath the upper voxel: its shadow stays free
    assert not solid[:, :9].any() and not solid[:, 11:].any()  # nothing beside the post
    # Through obstacle_boxes: one frame of a post's top, the post's column reaches the floor.
    depth = np.full((48, 64), np.nan)
    depth[41:, 30:34] = 0.6  # the post's front 0.6 m ahead, the bottom rows of the frame (0.2-0.3 m down)
    boxes = obstacle_boxes([(depth, camera)], options)
    lowest = min(b.p_WB[2] - b.size[2] / 2 for b in boxes)
    assert boxes and lowest == pytest.approx(0.0)
    flat = obstacle_boxes([(depth, camera)], OccupancyOptions(lower=(0.0, -0.5, 0.0), upper=(1.0, 0.5, 1.2),
                                                              voxel=0.05, min_points=1, stride=1))
    assert min(b.p_WB[2] - b.size[2] / 2 for b in flat) > 0.4
