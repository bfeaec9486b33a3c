"""The command line as CONTRACT.md gives it: scene, demo, and the errors users see."""

import json

import cv2
import numpy as np
import pytest
from pydrake.math import RigidTransform

from drake_grasp.cli.main import main
from drake_grasp.perception.camera import CameraModel
from drake_grasp.scenarios.scenario import shipped_scenarios


def test_scene_on_a_users_own_scenario(user_scenario, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["scene", str(user_scenario), "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["command"] == "scene" and "version" in report and report["wall_time_s"] > 0
    assert report["models"] == ["my_box"]
    cam = report["cameras"]["top"]
    assert (cam["width"], cam["height"], cam["fx"], cam["fy"], cam["cx"], cam["cy"]) == (640, 480, 600, 610, 319.0, 239.0)
    X_WC = RigidTransform(np.array(cam["X_WC"]))
    assert X_WC.translation() == pytest.approx([0, 0, 1.0])
    camera = CameraModel.from_dict(cam)
    depth = cv2.imread(str(out / "frames" / "top_depth.png"), cv2.IMREAD_UNCHANGED)
    color = cv2.imread(str(out / "frames" / "top_color.png"))
    assert depth.dtype == np.uint16 and color.shape == (480, 640, 3)
    assert (out / "frames" / "top_label.png").is_file()
    # The box's top-face centre (welded at z = 0.27 + 0.03) lands at its projected pixel and depth.
    uv, z = camera.project([0.05, -0.03, 0.30])
    u, v = np.round(uv[0]).astype(int)
    assert depth[v, u] == pytest.approx(z[0] * 1000, abs=2)
    assert tuple(color[v, u]) == pytest.approx((0.2 * 255, 0.2 * 255, 0.9 * 255), abs=60)  # red (BGR)
    assert "<html" in (out / "recording.html").read_text()[:2000].lower()


@pytest.mark.parametrize("name", sorted(shipped_scenarios()))
def test_scene_renders_every_shipped_scenario(name, tmp_path):
    out = tmp_path / name
    assert main(["scene", name, "--out", str(out), "--duration", "0.2"]) == 0
    report = json.loads((out / "report.json").read_text())
    for camera in report["cameras"]:
        color = cv2.imread(str(out / "frames" / f"{camera}_color.png"))
        depth = cv2.imread(str(out / "frames" / f"{camera}_depth.png"), cv2.IMREAD_UNCHANGED)
        assert color.std() > 10, "a blank frame"
        assert (depth > 0).mean() > 0.2, "the camera sees almost nothing"


def _error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    return err[0]


@pytest.mark.parametrize("text, expected", [
    ("directives: [\n", "malformed YAML"),
    ("camras: {}\n", "unknown key 'camras'"),
    ("cameras:\n  top: {widht: 640}\n", "unknown key 'cameras.top.widht'"),
    ("directives:\n- add_model: {name: x, file: nowhere.sdf}\n", "'directives[0].add_model.file': model file not found"),
    ("directives:\n- add_model: {name: x, file: package://nopkg/x.sdf}\n", "unknown package 'nopkg'"),
    ("plant_config: {time_step: fast}\n", "bad value 'fast' for 'plant_config.time_step'"),
    ("robots:\n  arm: {model: ghost}\n", "'robots.arm.model'"),
    ("- just a list\n", "must be a YAML mapping"),
])
def test_scenario_errors_name_the_file_and_key(tmp_path, capsys, text, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    line = _error(capsys, ["scene", str(path), "--out", str(tmp_path / "out")])
    assert str(path) in line and expected in line


def test_missing_scenario_file(tmp_path, capsys):
    line = _error(capsys, ["scene", str(tmp_path / "absent.yaml")])
    assert "absent.yaml" in line and "no such scenario" in line


def test_bad_option_is_one_line(capsys):
    line = _error(capsys, ["demo", "--pipeline", "nonsense"])
    assert "nonsense" in line


@pytest.mark.parametrize("argv", [["--trials", "1"], ["--pipeline", "pose-class", "--trials", "1"],
                                  ["--pipeline", "grasp-rectangle", "--trials", "1"]])
def test_demo_writes_the_contract_files(tmp_path, argv):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--seed", "3", *argv]) == 0
    report = json.loads((out / "report.json").read_text())
    for key in ("command", "seed", "version", "wall_time_s", "trials", "successes", "rows", "outcomes", "timing_s"):
        assert key in report
    assert report["seed"] == 3
    assert (out / "report.md").is_file() and (out / "recording.html").is_file()
    assert list((out / "frames").glob("*.png"))
    if "--trials" in argv:  # real trials, one record each
        assert report["trials"] == 1 and len((out / "trials.jsonl").read_text().splitlines()) == 1
        assert {"object", "grasp", "scenario", "arm", "trials", "successes"} <= set(report["rows"][0])
        record = json.loads((out / "trials.jsonl").read_text())  # the report counts what the record says
        assert report["outcomes"] == {record["outcome"]: 1}
        assert report["successes"] == report["rows"][0]["successes"] == int(record["outcome"] == "success")
        assert report["sensing"] == "realistic" and record["sensing"] == "realistic"
        assert set(report["estimate_error"]) >= {"translation_mm_median", "translation_mm_p95", "rotation_deg_median",
                                                 "rotation_deg_p95"}
        dot = (out / "diagram.dot").read_text()
        # The station one level deeper (diagram.dot, max_depth 2): its plant, scene graph and cameras beside the blocks.
        for block in ("perception_0", "grasp_transform", "ik", "trajectory_optimization", "planner", "MultibodyPlant",
                      "SceneGraph", "RgbdSensor"):
            assert block in dot


def test_outputs_are_written_atomically_with_normal_permissions(tmp_path):
    from drake_grasp.io import atomic_write_text

    path = atomic_write_text(tmp_path / "a" / "report.md", "hello\n")
    assert path.read_text() == "hello\n"
    assert path.stat().st_mode & 0o044 == 0o044  # readable by group and others, as with open()
    assert [p.name for p in path.parent.iterdir()] == ["report.md"]  # no temporary left behind


def test_an_obj_without_normals_is_a_one_line_error_naming_it(tmp_path, capsys):
    """Drake's renderer refuses an OBJ without vertex normals: the user is told which file, not a traceback."""
    corners = [(x, y, z) for z in (-0.02, 0.02) for y in (-0.02, 0.02) for x in (-0.02, 0.02)]
    faces = [(1, 4, 2), (1, 3, 4), (5, 6, 8), (5, 8, 7), (1, 2, 6), (1, 6, 5), (3, 7, 8), (3, 8, 4)]
    mesh = tmp_path / "plain.obj"
    mesh.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in corners) + "".join(f"f {a} {b} {c}\n" for a, b, c in faces))
    (tmp_path / "plain.sdf").write_text(
        '<?xml version="1.0"?><sdf version="1.9"><model name="plain"><link name="body"><inertial><mass>0.1</mass>'
        "<inertia><ixx>1e-5</ixx><iyy>1e-5</iyy><izz>1e-5</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia>"
        f"</inertial><visual name='v'><geometry><mesh><uri>{mesh}</uri></mesh></geometry></visual></link></model></sdf>")
    scenario = tmp_path / "scene.yaml"
    scenario.write_text(f"directives:\n- add_model: {{name: plain, file: 'file://{tmp_path / 'plain.sdf'}'}}\n"
                        "cameras:\n  cam: {name: cam, width: 64, height: 48}\n")
    line = _error(capsys, ["scene", str(scenario), "--out", str(tmp_path / "out")])
    assert str(mesh) in line and "normals" in line and str(scenario) in line
