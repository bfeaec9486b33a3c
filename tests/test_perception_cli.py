"""Perception through its two doors: a LeafSystem wired beside the station, and ``drake-grasp perceive``
on recorded frames (PNG/TIFF/.npy depth, a camera YAML)."""

import json

import cv2
import numpy as np
import pytest
import yaml
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_grasp.cli.main import main
from drake_grasp.io import depth_to_millimetres, write_png
from drake_grasp.perception.estimator_system import PoseEstimatorSystem
from drake_grasp.perception.markers import ColorMarkerPoseEstimator, MarkerTool
from drake_grasp.poses import pose_error
from drake_grasp.scenarios.scenario import load_scenario
from drake_grasp.scenarios.station import build_station


def test_pose_estimator_system_beside_the_station():
    station = build_station(load_scenario("pr2_tripod"))
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    context0 = station.diagram.CreateDefaultContext()
    camera = station.camera_model("head", context0)
    estimator = builder.AddSystem(PoseEstimatorSystem(ColorMarkerPoseEstimator(MarkerTool.for_object("wrench")), camera))
    for port, name in (("head.rgb_image", "color_image"), ("head.depth_image", "depth_image"), ("head.X_WC", "X_WC")):
        builder.Connect(station.diagram.GetOutputPort(port), estimator.GetInputPort(name))
    builder.ExportOutput(estimator.GetOutputPort("estimate"), "estimate")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    station.initialize(station.diagram.GetMyMutableContextFromRoot(context))
    simulator.AdvanceTo(0.25)  # the tripod holds the wrench still; frames at 0, 0.1, 0.2 s
    estimate = diagram.GetOutputPort("estimate").Eval(context)
    assert estimate.valid, estimate.reason
    hold = station.holds[0]
    X_WO_true = hold.object.CalcPoseInWorld(station.plant.GetMyContextFromRoot(context))
    translation, rotation = pose_error(estimate.X_WO, X_WO_true, "x_half_turn")
    assert translation < 0.003 and np.degrees(rotation) < 2.0


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A rendered frame of the tripod-held wrench saved as a user would record it."""
    folder = tmp_path_factory.mktemp("recorded")
    station = build_station(load_scenario("pr2_tripod"))
    context = station.diagram.CreateDefaultContext()
    station.initialize(context)
    images = station.render("head", context)
    camera = station.camera_model("head", context)
    write_png(folder / "rgb.png", images["rgb"])
    write_png(folder / "depth.png", depth_to_millimetres(images["depth"]))
    np.save(folder / "depth.npy", images["depth"])
    cv2.imwrite(str(folder / "depth.tiff"), images["depth"].astype(np.float32))
    (folder / "camera.yaml").write_text(yaml.safe_dump({k: v for k, v in camera.to_dict().items()}))
    X_WO = station.holds[0].object.CalcPoseInWorld(station.plant_context(context))
    return folder, X_WO


@pytest.mark.parametrize("depth_file", ["depth.png", "depth.npy", "depth.tiff"])
def test_perceive_on_recorded_frames(recorded, depth_file, capsys):
    folder, X_WO = recorded
    argv = ["perceive", "--method", "color-markers", "--object", "wrench", "--rgb", str(folder / "rgb.png"),
            "--depth", str(folder / depth_file), "--camera", str(folder / "camera.yaml"),
            "--annotate", str(folder / f"annotated_{depth_file}.png")]
    assert main(argv) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["valid"]
    assert np.linalg.norm(np.array(result["pose"]["xyz"]) - X_WO.translation()) < 0.003
    assert len(result["pose"]["quaternion_wxyz"]) == 4 and len(result["pose"]["rpy"]) == 3
    assert cv2.imread(str(folder / f"annotated_{depth_file}.png")) is not None


def test_perceive_on_a_black_frame_is_valid_false(recorded, tmp_path, capsys):
    folder, _ = recorded
    write_png(tmp_path / "black.png", np.zeros((480, 640, 3), np.uint8))
    write_png(tmp_path / "zero.png", np.zeros((480, 640), np.uint16))
    assert main(["perceive", "--method", "homography", "--object", "sticker_book", "--rgb", str(tmp_path / "black.png"),
                 "--depth", str(tmp_path / "zero.png"), "--camera", str(folder / "camera.yaml")]) == 0
    assert json.loads(capsys.readouterr().out)["valid"] is False


@pytest.mark.parametrize("broken, expected", [
    ("rgb", "not a readable colour image"), ("depth", "not a readable depth image"), ("camera", "missing field 'fx'"),
])
def test_perceive_malformed_inputs_exit_2(recorded, tmp_path, capsys, broken, expected):
    folder, _ = recorded
    paths = {"rgb": folder / "rgb.png", "depth": folder / "depth.png", "camera": folder / "camera.yaml"}
    bad = tmp_path / {"rgb": "bad.png", "depth": "bad.png", "camera": "bad.yaml"}[broken]
    bad.write_text("width: 640\nheight: 480\n" if broken == "camera" else "not an image")
    paths[broken] = bad
    code = main(["perceive", "--method", "color-markers", "--rgb", str(paths["rgb"]), "--depth", str(paths["depth"]),
                 "--camera", str(paths["camera"])])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.startswith("error: ") and str(bad) in err and expected in err
