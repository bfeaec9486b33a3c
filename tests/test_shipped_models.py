"""Fresh-seed regressions of the shipped models, tied to the README's figures: each scored on a small dataset
rendered here from a seed no model trained on. A model that lost what the README claims fails them."""

import numpy as np

from drake_grasp.learning.evaluation.rectangle_nets import evaluate
from drake_grasp.learning.models.rectangle_predictor import SHIPPED, load_checkpoint
from drake_grasp.pipelines.grasp_rectangle.dataset import run_dataset

FRESH_SEED = 880_001  # no shipped model's data came from it


def test_the_shipped_grasp_rectangle_model_never_saw_the_papers_objects_or_two_families():
    state = load_checkpoint(SHIPPED)
    assert "shipped" not in state["families"] and not {"ellipsoid", "tee"} & set(state["families"])
    assert len(state["families"]) == 8 and all(d["seed"] not in (None, FRESH_SEED) for d in state["data"])


def test_the_shipped_grasp_rectangle_model_on_a_fresh_seed(tmp_path):
    """README: 92 % on a fresh seed's 735 images (held-out instances and families alike). On 30 images a model
    at 92 % falls under 70 % about once in 2000 runs."""
    run_dataset(tmp_path, FRESH_SEED, limit=30, objects=40, check_every=10_000)
    fields = evaluate(tmp_path, SHIPPED)
    assert fields["split"] == "all" and fields["all"]["seen_in_training"] == 0
    assert fields["images"] >= 25 and fields["accuracy"] >= 0.7, fields["accuracy"]


def test_the_shipped_pose_class_mpcnn_on_a_fresh_seed(tmp_path):
    """README: Table I test I 1.5-2 % on fresh seeds (1980 crops). On the test I crops of 80 images spread over the
    design of a fresh seed (its own calibration, the shipped dictionary), a model at 2 % errs more than 10 % of the
    time about once in 500 runs."""
    from drake_grasp.learning.evaluation.mpcnn import evaluate as evaluate_mpcnn
    from drake_grasp.learning.models.pose_predictor import SHIPPED as MPCNN
    from drake_grasp.pipelines.pose_class.database import run_dataset as run_pose_database

    run_pose_database(tmp_path, FRESH_SEED, limit=80)
    fields = evaluate_mpcnn(tmp_path, MPCNN)
    assert fields["test1"]["images"] >= 40 and fields["test1"]["error_rate"] <= 0.10, fields["test1"]


def test_the_shipped_pr2_calibration_and_grasps_on_a_fresh_seed():
    """README: the shipped head camera within 0.5 %, 2 px and 3 mm / 0.3 deg, the PR2's encoder offsets that the
    views tell apart within 0.02 deg of its own, and 76-77 of 77 rows on fresh seeds. Here: the shipped files
    against the simulator's truth, and four rows of the design over its holders, sides and three objects, plus one
    dual-arm trial, on a fresh seed, every one a success."""
    from drake_grasp.perception.calibration import encoder_calibration_of
    from drake_grasp.perception.camera import CameraModel
    from drake_grasp.pipelines.trained_grasp.dual_arm import dual_design, run_dual_trial
    from drake_grasp.pipelines.trained_grasp.experiment import paper_design, shipped_grasps
    from drake_grasp.pipelines.trained_grasp.trial import HEAD_CAMERA, run_trial
    from drake_grasp.poses import pose_error
    from drake_grasp.scenarios.scenario import load_scenario
    from drake_grasp.scenarios.station import build_station

    scenario = load_scenario("pr2_tripod")
    scenario.sensing = "realistic"
    station = build_station(scenario)
    context = station.diagram.CreateDefaultContext()
    truth, shipped = station.camera_model("head", context), CameraModel.from_yaml(HEAD_CAMERA)
    assert abs(shipped.fx / truth.fx - 1) < 0.005 and abs(shipped.fy / truth.fy - 1) < 0.005
    assert np.hypot(shipped.cx - truth.cx, shipped.cy - truth.cy) < 2.0
    X_WM = station.plant.GetFrameByName(shipped.mount_frame.split("::")[1]).CalcPoseInWorld(
        station.plant_context(context))
    translation, rotation = pose_error(shipped.X_MC, X_WM.inverse() @ truth.X_WC)
    assert translation < 0.003 and np.degrees(rotation) < 0.3
    for name, measured in encoder_calibration_of(HEAD_CAMERA).items():
        if not name.endswith(("wrist_roll_joint", "head_tilt_joint")):  # a chain's last turn: its mount takes it
            own = station.encoder_offsets[station.plant.GetJointByName(name).position_start()]
            assert abs(np.degrees(measured - own)) < 0.02, name
    design, grasps = paper_design(), shipped_grasps()
    rows = [design[k] for k in (3, 11, 50, 57)]
    assert {(r.holder, r.side) for r in rows} == {(h, s) for h in ("tripod", "hand") for s in ("right", "left")}
    assert len({r.object for r in rows}) == 3
    outcomes = [run_trial(spec, FRESH_SEED, grasps).outcome for spec in rows]
    outcomes.append(run_dual_trial(dual_design(2, first_index=len(design))[1], FRESH_SEED, grasps).outcome)
    assert outcomes == ["success"] * 5, outcomes
