"""Colour-marker pose (paper eq. 1): exact maths, rendered accuracy, and honest refusals."""

import numpy as np
import pytest

from drake_grasp.commands.pose_scenes import sample_pose
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.markers import ColorMarkerPoseEstimator, MarkerTool, direction_cosines, fit_sphere_centre
from drake_grasp.poses import pose_error


@pytest.mark.parametrize("u, expected_deg", [
    ([1, 0, 0], [0, 90, 90]), ([0, -2, 0], [90, 180, 90]), ([1, 1, 0], [45, 45, 90]),
    ([1, 1, 1], [np.degrees(np.arccos(1 / np.sqrt(3)))] * 3), ([0, 0.5, -0.5], [90, 45, 135]),
])
def test_direction_cosines_of_known_vectors(u, expected_deg):
    assert np.degrees(direction_cosines(np.array(u, float))) == pytest.approx(expected_deg)


def test_sphere_centre_from_its_visible_cap():
    rng = np.random.default_rng(0)
    centre, radius = np.array([0.1, -0.05, 0.9]), 0.014
    normals = rng.normal(size=(400, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    surface = centre + radius * normals
    visible = surface[np.einsum("ij,ij->i", normals, surface) < 0]  # facing the camera at the origin
    fitted, residual = fit_sphere_centre(visible, radius)
    assert fitted == pytest.approx(centre, abs=1e-9) and residual < 1e-9
    # A plain centroid would be about 2r/3 short along the line of sight.
    assert np.linalg.norm(visible.mean(axis=0) - centre) > radius / 2


@pytest.fixture(scope="module")
def workspace():
    from drake_grasp.scenarios.scenario import load_scenario
    from drake_grasp.scenarios.station import build_station

    station = build_station(load_scenario("pr2_workspace"))
    context = station.diagram.CreateDefaultContext()
    station.initialize(context)
    return station, context


@pytest.mark.parametrize("name", ["screwdriver", "wrench"])
def test_rendered_tools_are_located_to_millimetres(workspace, name):
    station, context = workspace
    plant, plant_context = station.plant, station.plant_context(context)
    body = plant.GetBodyByName("body", plant.GetModelInstanceByName(name))
    parked = plant.GetFreeBodyPose(plant_context, body)
    tool = MarkerTool.for_object(name)
    estimator = ColorMarkerPoseEstimator(tool)
    rng = np.random.default_rng(11)
    errors = []
    for light in ["head", "head_dim", "head_side"] * 2:
        camera = station.camera_model(light, context)
        X_WO = sample_pose(rng, camera, np.array([0.13, 0.02, 0.015]), planar=False)
        plant.SetFreeBodyPose(plant_context, body, X_WO)
        images = station.render(light, context)
        estimate = estimator.estimate(images["rgb"], images["depth"], camera)
        assert estimate.valid, estimate.reason
        errors.append(pose_error(estimate.X_WO, X_WO, tool.symmetry))
    plant.SetFreeBodyPose(plant_context, body, parked)
    translation, rotation = np.array(errors).T
    assert np.median(translation) < 0.003 and translation.max() < 0.008
    assert np.degrees(np.median(rotation)) < 1.5


def test_nothing_to_see_is_a_valid_answer():
    camera = CameraModel(640, 480, 577.3, 577.3, 319.0, 239.0)
    estimator = ColorMarkerPoseEstimator(MarkerTool.for_object("wrench"))
    black = np.zeros((480, 640, 3), np.uint8)
    empty_depth = np.full((480, 640), np.nan, np.float32)
    assert not estimator.estimate(black, empty_depth, camera).valid
    grey = np.full((480, 640, 3), 128, np.uint8)
    grey[100:120, 100:120] = (240, 220, 0)  # a yellow patch, but no green one
    estimate = estimator.estimate(grey, np.full((480, 640), 1.0, np.float32), camera)
    assert not estimate.valid and "green" in estimate.reason


def test_markers_too_far_apart_are_refused():
    camera = CameraModel(640, 480, 577.3, 577.3, 319.0, 239.0)
    image = np.full((480, 640, 3), 100, np.uint8)
    image[200:215, 100:115] = (240, 220, 0)
    image[200:215, 500:515] = (0, 200, 30)
    estimate = ColorMarkerPoseEstimator(MarkerTool.for_object("screwdriver")).estimate(
        image, np.full((480, 640), 1.0, np.float32), camera)
    assert not estimate.valid and "apart" in estimate.reason


def test_unknown_tool_is_a_user_error():
    from drake_grasp.errors import UserError

    with pytest.raises(UserError, match="hammer"):
        MarkerTool.for_object("hammer")
