"""grasp-rectangle's robot side: deprojection, the grasp transform and the 5-DOF task flow end to end.

The trials here use a stand-in network (:class:`TruthRectangles`: a rectangle across the object from its true pose)
so that they test the robot's side alone; the trained network is tested in test_rectangle_models.py."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from drake_grasp.catalogue import SCREWDRIVER_HANDLE_X, TAPE_RADII
from drake_grasp.cli.main import main
from drake_grasp.errors import UserError
from drake_grasp.grasping.deprojection import DeprojectionError, deproject
from drake_grasp.grasping.targets import PlanFailure, PlanRequest
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.detections import RectangleDetection
from drake_grasp.perception.rectangles import GraspRectangle
from drake_grasp.pipelines.grasp_rectangle import trial as gr
from drake_grasp.pipelines.grasp_rectangle.experiment import paper_design, summarise
from drake_grasp.planning.planner import Mode


def _camera(skew: float = 0.0) -> CameraModel:
    """A camera 1 m above the plane z = 0, tilted 10 deg about its x axis, with skew."""
    X_WC = RigidTransform(RollPitchYaw(np.radians([190.0, 0.0, -90.0])), [0.0, 0.0, 1.0])
    return CameraModel(640, 480, 580.0, 575.0, 320.0, 240.0, skew, X_WC)


def _render_box(camera: CameraModel, half: tuple[float, float], height: float, yaw: float) -> np.ndarray:
    """Depth (m along the optical axis) of the plane z = 0 with a box (half sizes, height, yaw) at the origin."""
    rows, cols = np.mgrid[0:camera.height, 0:camera.width]
    uv = np.column_stack([cols.ravel(), rows.ravel()]).astype(float)
    R = camera.X_WC.rotation().matrix()
    rays = (R @ camera.deproject_camera(uv, 1.0).T).T  # W direction per unit optical depth
    origin = camera.X_WC.translation()
    depth = -origin[2] / rays[:, 2]  # on the plane
    top = (height - origin[2]) / rays[:, 2]  # on the box's top plane
    p = origin + top[:, None] * rays
    c, s = np.cos(yaw), np.sin(yaw)
    local = np.column_stack([c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1]])
    on_top = (np.abs(local[:, 0]) <= half[0]) & (np.abs(local[:, 1]) <= half[1])
    depth[on_top] = top[on_top]
    return depth.reshape(camera.height, camera.width)


def _rectangle_across(camera: CameraModel, p_W: np.ndarray, closing_yaw: float, opening_m: float,
                      jaw_m: float) -> GraspRectangle:
    axis = np.array([np.cos(closing_yaw), np.sin(closing_yaw), 0.0])
    jaw = np.array([-axis[1], axis[0], 0.0])
    uv, _ = camera.project(np.vstack([p_W, p_W - axis * opening_m / 2, p_W + axis * opening_m / 2,
                                      p_W - jaw * jaw_m / 2, p_W + jaw * jaw_m / 2]))
    d = uv[2] - uv[1]
    return GraspRectangle(uv[0, 0], uv[0, 1], float(np.arctan2(-d[1], d[0])), float(np.linalg.norm(d)),
                          float(np.linalg.norm(uv[4] - uv[3])))


@pytest.mark.parametrize("skew", [0.0, 3.0])
def test_deprojection_gives_the_centre_yaw_opening_and_width_on_the_objects_top(skew):
    camera = _camera(skew)
    yaw, height = np.radians(25.0), 0.03
    depth = _render_box(camera, (0.04, 0.01), height, yaw)  # 80 x 20 mm, 30 mm tall
    closing = yaw + np.pi / 2  # across its 20 mm
    rectangle = _rectangle_across(camera, np.array([0.0, 0.0, height]), closing, 0.032, 0.016)
    grasp = deproject(rectangle, depth, camera)
    np.testing.assert_allclose(grasp.p_W, [0.0, 0.0, height], atol=5e-4)
    assert abs((grasp.yaw - closing + np.pi / 2) % np.pi - np.pi / 2) < np.radians(0.5)
    assert grasp.opening == pytest.approx(0.032, abs=5e-4)
    assert grasp.jaw == pytest.approx(0.016, abs=5e-4)
    assert grasp.top_height == pytest.approx(height, abs=1e-6)
    assert grasp.support_height == pytest.approx(0.0, abs=1e-6)
    assert grasp.width == pytest.approx(0.020, abs=2.5e-3)  # a pixel is 1.7 mm here


def test_deprojection_without_depth_is_an_error():
    camera = _camera()
    depth = np.full((480, 640), np.nan)
    with pytest.raises(DeprojectionError, match="no depth"):
        deproject(GraspRectangle(320, 240, 0.0, 20, 10), depth, camera)


class TruthRectangles:
    """A stand-in network for testing the robot's side: a rectangle across the object at its true pose (the
    screwdriver at its handle, the tape roll across its wall), or ``offset`` m beside it (along the closing)."""

    def __init__(self, camera: CameraModel, offset: float = 0.0):
        self.camera, self.offset, self.X_WO, self.name = camera, offset, None, None

    def predict(self, rgb, depth, focal_px=None):
        R, p = self.X_WO.rotation(), self.X_WO.translation()
        if self.name not in gr.TABLE_III_OBJECTS:  # a user's box, long along its x: across it at its middle
            p, closing = p, R.col(1)
        elif self.name == "tape_roll":
            p, closing = p + R.col(0) * np.mean(TAPE_RADII), R.col(0)
        else:
            axis = R.col(0) if self.name in ("screwdriver", "marker") else R.col(2)
            p = p + axis * (SCREWDRIVER_HANDLE_X if self.name == "screwdriver" else 0.0)
            closing = np.array([-axis[1], axis[0], 0.0])
        p = p + closing * self.offset
        yaw = float(np.arctan2(closing[1], closing[0]))
        return [(_rectangle_across(self.camera, p, yaw, 0.032, 0.016), 0.9)]


@pytest.fixture(scope="module")
def truth_rig():
    camera = gr.shipped_camera()
    network = TruthRectangles(camera)
    return gr.make_rig(network, camera, gr.measured_bench(), serial=gr.SIMULATED), network


def _run(rig_and_network, monkeypatch, name: str, trial: int, offset: float = 0.0):
    rig, network = rig_and_network
    network.offset = offset
    resting = gr.resting_pose

    def spy(X_WB, object_name, yaw, xy):
        network.X_WO, network.name = resting(X_WB, object_name, yaw, xy), object_name
        return network.X_WO

    monkeypatch.setattr(gr, "resting_pose", spy)
    return gr.run_trial(gr.RectangleTrialSpec(trial, name, 36.0 * trial), 0, rig=rig)


def test_a_pick_runs_the_papers_task_flow_and_streams_the_angles(truth_rig, monkeypatch):
    result = _run(truth_rig, monkeypatch, "glue_stick", 0)
    assert result.outcome == "success", result.reason
    assert result.drop_error_mm < gr.DROP_TOLERANCE * 1000
    assert result.open_width_mm < 40.0  # opened to the rectangle's 32 mm and a margin, not as wide as it goes
    assert result.estimate_error_mm < 3.0 and result.estimate_error_deg < 3.0
    assert result.serial_frames > 50 and result.serial_failures == 0  # 20 Hz over the whole trial
    rig = truth_rig[0]
    assert len(rig.microcontroller.received) >= result.serial_frames


def test_a_grasp_beside_the_object_fails_the_post_pick_check(truth_rig, monkeypatch):
    result = _run(truth_rig, monkeypatch, "marker", 1, offset=0.04)
    assert result.outcome == "dropped" and "post-pick check" in result.reason


def test_the_task_flow_is_pre_pick_pick_post_pick_drop_home_again(truth_rig, monkeypatch):
    result = _run(truth_rig, monkeypatch, "bottle_cap", 2)
    assert result.outcome == "success", result.reason
    assert result.modes == [m.value for m in (Mode.GET_POSE, Mode.PRE_GRASP, Mode.GRASP, Mode.CLOSE, Mode.LIFT,
                                              Mode.PLACE, Mode.OPEN, Mode.RETURN, Mode.DONE)]


def test_a_rectangle_wider_than_the_gripper_is_skipped_and_said(truth_rig):
    rig, _ = truth_rig
    camera = gr.shipped_camera()
    station = rig.station
    context = station.diagram.CreateDefaultContext()
    depth = station.render(gr.CAMERA, context)["depth"]
    p_W = rig.X_WB @ np.array([0.08, 0.0, 0.0])
    wide = _rectangle_across(camera, p_W, 0.0, 0.08, 0.016)
    request = PlanRequest([RectangleDetection(valid=True, rectangles=[wide])],
                          station.plant.GetPositions(station.plant_context(context), station.robots[gr.ROBOT].model),
                          station.robots[gr.ROBOT].home, depth, camera, 0.0)
    failure = rig.trial.grasp_transform.transform.targets(request, gr.RectangleTask("marker", p_W))
    assert isinstance(failure, PlanFailure) and failure.outcome == "unreachable" and "the gripper" in failure.reason


def test_the_design_is_table_iii_and_the_report_counts_it(tmp_path):
    design = paper_design()
    assert len(design) == 50 and {s.object for s in design[:5]} == set(gr.TABLE_III_OBJECTS)
    records = [{"trial": s.trial, "object": s.object, "scenario": s.scenario, "outcome": "success" if s.trial else
                "dropped", "reason": "", "yaw_deg": s.yaw_deg, "estimate_error_mm": 1.0, "estimate_error_deg": 2.0,
                "drop_error_mm": 5.0, "perception_s": 0.02, "planning_s": 0.2, "wall_time_s": 10.0}
               for s in design]
    fields, body = summarise(records, tmp_path)
    assert fields["trials"] == 50 and fields["successes"] == 49 and fields["outcomes"] == {"success": 49, "dropped": 1}
    assert "**49/50**" in body and (tmp_path / "successes.png").is_file()


def test_the_report_shows_table_ii_when_the_run_made_one(tmp_path):
    from drake_grasp.io import write_json

    write_json(tmp_path / "table2.json", {"seed": 4, "dataset": "dataset", "models": [
        {"arch": "compact", "parameters": 299093, "train_accuracy": 0.95, "train_mean_iou": 0.7, "accuracy": 0.92,
         "mean_iou": 0.62, "latency_ms": 13.0, "trained_on": "seeds 101-103", "compute": "CPU, 1 thread, 20 min",
         "checkpoint": "compact.pt", "images": 150, "seen_in_training": 0, "trained_families": ["box", "ring"],
         "held_out_instances": {"images": 100, "accuracy": 0.95, "mean_iou": 0.6},
         "held_out_families": {"images": 35, "accuracy": 0.9, "mean_iou": 0.6},
         "paper_objects": {"images": 15, "accuracy": 0.8, "mean_iou": 0.6}}]})
    records = [{"trial": 0, "object": "marker", "scenario": gr.SCENARIO, "outcome": "success", "reason": "",
                "yaw_deg": 0.0, "estimate_error_mm": 1.0, "estimate_error_deg": 2.0, "drop_error_mm": 5.0,
                "perception_s": 0.02, "planning_s": 0.2, "wall_time_s": 10.0}]
    fields, body = summarise(records, tmp_path)
    assert fields["table_ii"][0]["accuracy"] == 0.92
    assert "**Table II**" in body and "vgg16 train 84.4% (IoU 0.48), test 78.2% (IoU 0.45)" in body
    assert "| 0.95 (100) | 0.9 (35) | 0.8 (15) |" in body and "compact trained on box, ring" in body


def test_table_ii_columns_by_what_an_image_shows():
    from drake_grasp.pipelines.grasp_rectangle.experiment import image_kind

    trained = {"box", "ring"}
    assert image_kind(["box", "ring"], trained) == "held_out_instances"
    assert image_kind(["box", "tee"], trained) == "held_out_families"  # one unseen family in the scene is enough
    assert image_kind(["shipped"], trained) == "paper_objects"


BLOCK = """<?xml version="1.0"?>
<sdf version="1.9" xmlns:drake="http://drake.mit.edu"><model name="m"><link name="block">
  <inertial><mass>0.04</mass><inertia><ixx>2e-5</ixx><iyy>2e-5</iyy><izz>2e-5</izz><ixy>0</ixy><ixz>0</ixz>
  <iyz>0</iyz></inertia></inertial>
  <visual name="v"><geometry><box><size>0.07 0.022 0.02</size></box></geometry>
    <material><diffuse>0.8 0.2 0.2 1</diffuse></material></visual>
  <collision name="c"><geometry><box><size>0.07 0.022 0.02</size></box></geometry>
    <drake:proximity_properties><drake:compliant_hydroelastic/><drake:hydroelastic_modulus>5e7</drake:hydroelastic_modulus>
    <drake:mesh_resolution_hint>0.005</drake:mesh_resolution_hint><drake:mu_dynamic>0.8</drake:mu_dynamic>
    </drake:proximity_properties></collision>
</link></model></sdf>
"""


def test_a_users_object_file_is_dropped_settles_and_is_picked(tmp_path, monkeypatch):
    block = tmp_path / "red_block.sdf"
    block.write_text(BLOCK)
    camera = gr.shipped_camera()
    network = TruthRectangles(camera)
    rig = gr.make_rig(network, camera, gr.measured_bench(), files=(str(block),))
    assert rig.objects == ("red_block",) and rig.station.object_body("red_block").name() == "block"
    plant = rig.station.plant  # the user's object alone: none of the scenario's own lies on the bench
    assert not any(plant.HasModelInstanceNamed(name) for name in gr.TABLE_III_OBJECTS)
    spec = paper_design((str(block),))[3]
    assert spec.object == "red_block" and spec.files == (str(block),) and len(paper_design((str(block),))) == 10
    settled = gr.settled_pose(spec.files, "red_block", np.array([0.08, 0.0]), 0.4)
    height = (rig.X_WB.inverse() @ settled).translation()[2]
    assert 0.004 < height < 0.011  # at rest on its largest face (the bench's point contact lets it sink some mm)
    network.X_WO, network.name = settled, "red_block"
    monkeypatch.setattr(gr, "settled_pose", lambda *args: network.X_WO)  # the network sees where the trial lays it
    result = gr.run_trial(gr.RectangleTrialSpec(0, "red_block", 0.0, (str(block),)), 0, rig=rig)
    assert result.outcome == "success", result.reason
    assert result.estimate_error_mm < 3.0 and result.estimate_error_deg is None  # from its centre of mass


def test_bad_object_files_are_one_line_errors(tmp_path, capsys):
    from drake_grasp.scenarios.scenario import load_scenario, with_object_files

    (tmp_path / "bench.sdf").write_text(BLOCK)
    (tmp_path / "two words.sdf").write_text(BLOCK)
    (tmp_path / "mesh.obj").write_text("v 0 0 0\n")
    for file, message in ((tmp_path / "none.sdf", "no such object file"), (tmp_path / "mesh.obj", "SDFormat"),
                          (tmp_path / "bench.sdf", "already has a model named 'bench'"),
                          (tmp_path / "two words.sdf", "letters, digits")):
        with pytest.raises(UserError, match=message):
            with_object_files(load_scenario(gr.SCENARIO), [file])
    assert main(["reproduce", "pose-class", "--objects", str(tmp_path / "bench.sdf"), "--trials", "1",
                 "--out", str(tmp_path / "r")]) == 2
    (tmp_path / "tet.obj").write_text("v 0 0 0\nv 0.02 0 0\nv 0 0.02 0\nv 0 0 0.02\nf 1 2 3\nf 1 2 4\nf 1 3 4\n"
                                      "f 2 3 4\n")
    (tmp_path / "tet.sdf").write_text(BLOCK.replace("<box><size>0.07 0.022 0.02</size></box>",
                                                    "<mesh><uri>tet.obj</uri></mesh>"))
    capsys.readouterr()
    assert main(["reproduce", "grasp-rectangle", "--objects", str(tmp_path / "tet.sdf"), "--trials", "1",
                 "--out", str(tmp_path / "r")]) == 2  # said before any trial runs
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "tet.obj: an OBJ mesh without vertex normals" in err[0]


def test_poisoned_truth_the_bench_in_the_plant_moves_no_decision(monkeypatch):
    """The same frame decided twice, the second time with every reading of the bench's true pose 5 cm off: the
    region the detector looks in, the grasp and the drop place must come out the same (they rest on the bench as
    calibrated)."""
    camera = gr.shipped_camera()

    class Fixed:  # a network that sees one rectangle on the frame, whatever the truth
        def predict(self, rgb, depth, focal_px=None):
            return [(_rectangle_across(camera, gr.measured_bench() @ np.array([0.08, 0.0, 0.01]), 0.3, 0.03, 0.016),
                     0.9)]

    def decide(rig):
        station = rig.station
        context = station.diagram.CreateDefaultContext()
        depth = station.render(gr.CAMERA, context)["depth"]
        q = station.plant.GetPositions(station.plant_context(context), station.robots[gr.ROBOT].model)
        detection = rig.detector.estimate(np.zeros((480, 640, 3), np.uint8), depth, camera)
        drop = rig.X_WB_measured @ np.array([*gr.DROP_B, 0.0])
        request = PlanRequest([detection], q, station.robots[gr.ROBOT].home, depth, camera, 0.0)
        targets = rig.trial.grasp_transform.transform.targets(request, gr.RectangleTask("marker", drop))
        poses = [np.vstack([a[gr.ARM].X_WG.GetAsMatrix4(), *(X.GetAsMatrix4() for X in a[gr.ARM].X_WG_places)])
                 for a in targets.objects[0]]
        return rig.detector.roi.copy(), poses, drop

    honest = decide(gr.make_rig(Fixed(), camera, gr.measured_bench()))
    true_bench = gr.bench_top
    monkeypatch.setattr(gr, "bench_top", lambda station, context: true_bench(station, context) @ RigidTransform(
        RollPitchYaw(0.0, 0.0, 0.1), [0.05, -0.05, 0.05]))
    poisoned = decide(gr.make_rig(Fixed(), camera, gr.measured_bench()))
    assert (honest[0] == poisoned[0]).all() and honest[0].any()
    assert len(honest[1]) == len(poisoned[1]) > 0 and all(np.allclose(a, b) for a, b in zip(honest[1], poisoned[1]))
    assert np.allclose(honest[2], poisoned[2])
