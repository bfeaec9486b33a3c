"""Realistic sensing: noisy frames and a camera pose from the encoders, seeded per trial; ideal is the truth."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_grasp.perception.sensing import camera_colour, kinect_depth
from drake_grasp.poses import pose_error
from drake_grasp.scenarios.scenario import load_scenario
from drake_grasp.scenarios.station import build_station


@pytest.fixture(scope="module")
def stations():
    built = {}
    for sensing in ("ideal", "realistic"):
        scenario = load_scenario("pr2_tripod")
        scenario.sensing = sensing
        scenario.cameras["head"].label = False
        built[sensing] = build_station(scenario)
    return built


def _frames(station, seed):
    simulator = Simulator(station.diagram)
    context = simulator.get_mutable_context()
    station.initialize(context)
    station.set_sensing_seed(context, seed)
    simulator.Initialize()
    simulator.AdvanceTo(0.15)
    port = station.diagram.GetOutputPort
    return (port("head.rgb_image").Eval(context).data[:, :, :3].copy(),
            port("head.depth_image").Eval(context).data[:, :, 0].copy(),
            port("head.X_WC_measured").Eval(context), port("head.X_WC_frame").Eval(context))


def test_ideal_sensing_is_the_renderer_and_the_true_pose(stations):
    rgb, depth, X_measured, X_true = _frames(stations["ideal"], (0, 0))
    assert pose_error(X_measured, X_true) == (0.0, 0.0)


def test_realistic_sensing_is_noisy_seeded_per_trial_and_near_the_truth(stations):
    ideal_rgb, ideal_depth, _, _ = _frames(stations["ideal"], (0, 0))
    rgb, depth, X_measured, X_true = _frames(stations["realistic"], (3, 1))
    again = _frames(stations["realistic"], (3, 1))
    other = _frames(stations["realistic"], (3, 2))
    assert np.array_equal(rgb, again[0]) and np.array_equal(depth, again[1], equal_nan=True)  # a pure function
    assert not np.array_equal(rgb, other[0])
    both = (ideal_depth > 0) & (depth > 0) & np.isfinite(ideal_depth)
    difference = np.abs(depth[both] - ideal_depth[both])
    assert 0.0005 < np.median(difference) < 0.01  # mm-level noise at a metre
    seen = np.isfinite(ideal_depth) & (ideal_depth > 0)
    assert 0.002 < np.mean(depth[seen] == 0) < 0.1  # dropouts
    assert 1.0 < np.abs(rgb.astype(float) - ideal_rgb).mean() < 40.0
    translation, rotation = pose_error(X_measured, X_true)
    assert 0.0 < translation < 0.015 and 0.0 < np.degrees(rotation) < 1.5  # 0.2 deg encoders, 2 mm mount
    assert pose_error(other[2], X_measured)[0] > 0  # another trial, another calibration


def test_the_sensor_models_alone():
    rng = np.random.default_rng(0)
    depth = np.full((40, 40), 1.0, np.float32)
    depth[:, 20:] = 2.0  # a depth edge
    noisy = kinect_depth(depth, rng)
    assert np.isnan(noisy[:, 19:21]).mean() > 0.2  # the edge loses returns
    steps = np.unique(np.round(noisy[np.isfinite(noisy) & (depth == 1.0)], 6))
    assert len(steps) < 10  # quantised disparity: a few levels near 1 m, 2.9 mm apart
    image = np.full((10, 10, 3), 100, np.uint8)
    assert not np.array_equal(camera_colour(image, rng, 1.1), image)
    assert camera_colour(np.full((10, 10, 3), 250, np.uint8), rng, 1.15).max() == 255  # saturates, no wrap


def test_the_floor_corrects_the_believed_cameras_tilt_and_height(stations):
    from drake_grasp.perception.camera_pose import ReferencePlane, refine_camera_pose

    station = stations["realistic"]
    camera = station.camera_model("head", station.diagram.CreateDefaultContext())

    def tilt_and_height(X, X_true):
        rotation = (X.rotation() @ X_true.rotation().inverse()).ToAngleAxis()
        v = rotation.axis() * rotation.angle()
        return np.degrees(np.linalg.norm(v[:2])), abs(X.translation()[2] - X_true.translation()[2])

    for trial in range(3):
        _, depth, X_measured, X_true = _frames(station, (8, trial))
        refined = refine_camera_pose(np.where(depth > 0, depth, np.nan), camera.with_pose(X_measured), ReferencePlane())
        assert refined.refined and refined.points > 1000
        tilt, height = tilt_and_height(refined.X_WC, X_true)
        assert tilt < 0.05 and height < 0.001, (tilt, height)  # deg, m (0.033 deg the worst of these three)
        heading_before = (X_measured.rotation() @ X_true.rotation().inverse()).ToAngleAxis()
        heading_after = (refined.X_WC.rotation() @ X_true.rotation().inverse()).ToAngleAxis()
        # What a plane cannot tell (the heading) is left as it was.
        assert abs((heading_after.axis() * heading_after.angle())[2]
                   - (heading_before.axis() * heading_before.angle())[2]) < np.radians(0.02)
    nothing = np.full_like(depth, np.nan)
    assert not refine_camera_pose(nothing, camera.with_pose(X_measured), ReferencePlane()).refined


def test_the_arms_encoders_read_off_and_the_pd_servos_the_reading(stations):
    """Realistic sensing puts every posture joint's reading off by the robot's own offset (the same in every
    trial, and the one the camera's kinematics reads); the joint settles off its command by it while the robot
    reads its command. Ideal: exact."""
    from drake_grasp.perception.sensing import ENCODER_SIGMA

    readings = {}
    for sensing, seed in (("ideal", (0, 0)), ("realistic", (3, 1)), ("realistic", (3, 2))):
        station = stations[sensing]
        layout = station.robots["pr2"]
        simulator = Simulator(station.diagram)
        context = simulator.get_mutable_context()
        station.initialize(context)
        station.set_sensing_seed(context, seed)
        simulator.AdvanceTo(1.0)
        measured = station.diagram.GetOutputPort("pr2.position_measured").Eval(context).copy()
        state = station.diagram.GetOutputPort("pr2.state").Eval(context)
        q_true = station.plant.GetPositions(station.plant_context(context), layout.model)
        posture = layout.position_slices[layout.posture_actuator_indices()]
        assert np.allclose(state[posture], measured)
        assert np.allclose(measured, layout.home, atol=2e-4), sensing  # the robot reads what it commanded
        offsets = measured - q_true[posture]
        readings[(sensing, seed)] = offsets
        if sensing == "ideal":
            assert np.allclose(offsets, 0.0, atol=2e-4) and station.encoder_offsets  # the robot's, not read
            continue
        expected = np.array([station.encoder_offsets[station.plant.GetJointByName(j, layout.model).position_start()]
                             for j in layout.posture_joints])
        assert np.allclose(offsets, expected, atol=2e-4)
        arm = [k for k, j in enumerate(layout.posture_joints) if j.startswith("r_")]
        assert np.abs(offsets[arm]).max() > 0.2 * ENCODER_SIGMA["revolute"]  # the arm's joints too
    assert np.allclose(readings[("realistic", (3, 1))], readings[("realistic", (3, 2))], atol=2e-4)  # one robot


def test_a_depth_image_through_a_believed_camera(stations):
    """The station renders through any camera model: through its own camera the image is the sensor's; moved
    1 cm along its optical axis, the depth at the principal point shrinks by 1 cm."""
    from pydrake.math import RigidTransform

    station = stations["ideal"]
    context = station.diagram.CreateDefaultContext()
    station.initialize(context)
    camera = station.camera_model("head", context)
    rendered = station.render("head", context, ("depth",))["depth"]
    assert np.array_equal(station.render_depth_as("head", context, camera), rendered, equal_nan=True)
    nearer = station.render_depth_as("head", context, camera.with_pose(camera.X_WC @ RigidTransform([0, 0, 0.01])))
    centre = int(camera.cy), int(camera.cx)  # the pixel on the optical axis (OpenCV's centres)
    assert rendered[centre] - nearer[centre] == pytest.approx(0.01, abs=2e-4)
