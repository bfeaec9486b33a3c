"""The camera model: exact maths, and agreement with what RgbdSensor renders."""

import numpy as np
import pytest
from pydrake.common.schema import Rotation
from pydrake.math import RigidTransform, RollPitchYaw

from drake_grasp.perception.camera import CameraModel
from drake_grasp.scenarios.scenario import load_scenario
from drake_grasp.scenarios.station import build_station


def test_projection_round_trip_with_skew():
    X_WC = RigidTransform(RollPitchYaw(0.3, -0.2, 1.1), [0.4, -0.1, 1.2])
    camera = CameraModel(640, 480, 580.0, 590.0, 321.3, 238.7, skew=1.5, X_WC=X_WC)
    rng = np.random.default_rng(0)
    p_C = np.column_stack([rng.uniform(-0.3, 0.3, 50), rng.uniform(-0.2, 0.2, 50), rng.uniform(0.4, 2.0, 50)])
    p_W = (X_WC.multiply(p_C.T)).T
    uv, z = camera.project(p_W)
    assert z == pytest.approx(p_C[:, 2])
    assert camera.deproject(uv, z) == pytest.approx(p_W, abs=1e-12)
    # Principal point maps to the optical axis.
    assert camera.deproject_camera([[321.3, 238.7]], 2.0)[0] == pytest.approx([0, 0, 2.0])


def test_rendered_box_lands_where_the_camera_model_predicts(user_scenario):
    station = build_station(load_scenario(user_scenario))
    simulator, context = station.simulator()
    simulator.AdvanceTo(0.15)
    camera = station.camera_model("top", context)
    assert (camera.fx, camera.fy, camera.cx, camera.cy) == (600.0, 610.0, 319.0, 239.0)
    depth = station.diagram.GetOutputPort("top.depth_image").Eval(context).data.squeeze()
    label = station.diagram.GetOutputPort("top.label_image").Eval(context).data.squeeze()
    body = station.plant.GetBodyByName("my_box_link")
    X_WB = body.EvalPoseInWorld(station.plant_context(context))
    # Points on the top face (z = +0.03 in the box frame), their pixels and depths.
    p_B = np.array([[x, y, 0.03] for x in (-0.04, 0.0, 0.035) for y in (-0.03, 0.0, 0.025)])
    uv, z = camera.project((X_WB.multiply(p_B.T)).T)
    for (u, v), expected in zip(uv, z):
        assert depth[round(v), round(u)] == pytest.approx(expected, abs=0.002)
        assert label[round(v), round(u)] == int(body.index())
    # A corner projects onto the silhouette: inside just within, background just beyond.
    corner_uv, _ = camera.project(X_WB.multiply(np.array([0.05, 0.04, 0.03])))
    centre_uv, _ = camera.project(X_WB.translation())
    direction = (corner_uv[0] - centre_uv[0]) / np.linalg.norm(corner_uv[0] - centre_uv[0])
    inside = np.round(corner_uv[0] - 3 * direction).astype(int)
    outside = np.round(corner_uv[0] + 3 * direction).astype(int)
    assert label[inside[1], inside[0]] == int(body.index())
    assert label[outside[1], outside[0]] != int(body.index())


def test_pixel_centres_follow_opencv(user_scenario):
    """Rendered depth of a tilted box face agrees with the pinhole model at (u, v) = (column, row)."""
    scenario = load_scenario(user_scenario)
    scenario.directives[1].add_weld.X_PC.rotation = Rotation(RollPitchYaw(0.0, np.radians(35), 0.3))
    station = build_station(scenario)
    context = station.diagram.CreateDefaultContext()
    camera = station.camera_model("top", context)
    depth = station.render("top", context)["depth"]
    X_WB = station.plant.GetBodyByName("my_box_link").EvalPoseInWorld(station.plant_context(context))
    X_CB = camera.X_WC.inverse() @ X_WB
    n_C, p_C = X_CB.rotation().col(2), X_CB @ np.array([0, 0, 0.03])  # the top face's plane
    uv, _ = camera.project(X_WB @ np.array([0.0, 0.0, 0.03]))
    c0, r0 = np.round(uv[0]).astype(int)
    for c, r in [(c0 + dc, r0 + dr) for dc in (-8, 0, 8) for dr in (-6, 0, 6)]:
        ray = camera.deproject_camera([[c, r]], 1.0)[0]
        assert depth[r, c] == pytest.approx((n_C @ p_C) / (n_C @ ray) * ray[2], abs=2e-5)


def test_rays_meet_the_table_where_the_points_are():
    from pydrake.math import RigidTransform, RollPitchYaw

    from drake_grasp.perception.camera import CameraModel

    X_WC = RigidTransform(RollPitchYaw(np.radians(-125.0), 0.0, np.pi), [0.15, 0.74, 1.24])  # 35 deg above a table
    camera = CameraModel(640, 480, 577.3, 577.3, 319.5, 239.5, 0.0, X_WC)
    p_W = np.array([[0.15, 0.0, 0.72], [0.3, -0.1, 0.72], [0.0, 0.2, 0.72]])
    uv, z = camera.project(p_W)
    assert np.all(z > 0)
    np.testing.assert_allclose(camera.ray_to_plane(uv, 0.72), p_W, atol=1e-9)
    assert np.isnan(camera.ray_to_plane(np.array([[320.0, 0.0]]), 5.0)).all()  # the plane is behind that ray
