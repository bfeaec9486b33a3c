"""trained-grasp's wide presentations: the design, the poses, the claim check and the report."""

from collections import Counter

import numpy as np
import pytest

from drake_grasp.cli.main import main
from drake_grasp.pipelines.trained_grasp.experiment import EXPERIMENT, shipped_grasps, summarise
from drake_grasp.pipelines.trained_grasp.trial import (
    TRIPOD_CLEARANCE,
    WIDE_REGION,
    TrialRun,
    present,
    run_trial,
    trial_rig,
)
from drake_grasp.pipelines.trained_grasp.wide import FIRST_TRIAL, claim_verdict, heading, wide_design
from drake_grasp.trials.experiment import DesignOptions


def test_the_wide_design_covers_every_row_for_both_holders_and_stays_apart_from_the_papers():
    design = EXPERIMENT.design(DesignOptions(presentations="wide"))
    assert len(design) == 64 and design == wide_design()
    assert all(s.presentation == "wide" and s.side == "any" and s.trial >= FIRST_TRIAL for s in design)
    assert Counter(s.holder for s in design) == {"tripod": 32, "hand": 32}
    assert Counter((s.object, s.grasp) for s in design[:16]).keys() >= {("wrench", "top"), ("screwdriver", "top"),
                                                                       ("wrench", "side")}
    assert {s.object for s in design if s.grasp == "side"} == {"wrench", "sticker_book", "cartoon_book"}
    assert len(EXPERIMENT.design(DesignOptions(trials=5, presentations="wide"))) == 5


@pytest.mark.parametrize("holder", ["tripod", "hand"])
def test_wide_poses_fill_the_workspace_at_any_tilt_as_far_as_the_holder_can(holder):
    rig = trial_rig(holder, "wrench")
    hold = rig.station.holds[0]
    trial = TrialRun(rig.trial)
    rng = np.random.default_rng(11)
    poses = [present(rig, trial, 0, rng, "wrench", "any", None, presentation="wide") for _ in range(200)]
    p_WO = np.array([X.translation() for X in poses])
    lower, upper = np.array(WIDE_REGION).T
    assert np.all(p_WO >= lower) and np.all(p_WO <= upper)
    assert (p_WO[:, 1] < 0).any() and (p_WO[:, 1] > 0).any()
    x_up = np.array([X.rotation().matrix()[2, 0] for X in poses])
    assert x_up.min() < -0.8 and x_up.max() > 0.8  # the tool axis anywhere from down to up
    p_OB = (hold.X_HO.inverse() @ hold.holder.GetFixedPoseInBodyFrame().inverse()).translation()
    for X_WO in poses:
        R_WH = (X_WO @ hold.X_HO.inverse()).rotation().matrix()
        if holder == "tripod":
            assert R_WH[2, 2] >= 0.0 and (X_WO @ p_OB)[0] >= TRIPOD_CLEARANCE
        else:
            assert -R_WH[0, 0] >= 0.0


@pytest.mark.parametrize("x_axis, side, expected", [
    ([1, 0, 0], "right", "forward"), ([-1, 0.1, 0], "left", "back"), ([0, -1, 0], "right", "outward"),
    ([0, -1, 0], "left", "inward"), ([0.1, 0.2, -0.95], "left", "vertical"), ([0.5, 0.8, 0.2], "left", "outward"),
])
def test_headings_are_seen_from_the_arm_on_the_objects_side(x_axis, side, expected):
    assert heading({"x_axis_W": x_axis, "side": side}) == expected


def _counts(known, reachable):
    return {"trials": known, "reach_known": known, "reachable": reachable, "successes": reachable}


@pytest.mark.parametrize("bad, good, verdict", [
    ((10, 1), (10, 9), "supported"), ((10, 9), (10, 10), "not supported"), ((10, 5), (10, 10), "partly supported"),
    ((2, 0), (10, 10), "too few trials"),
])
def test_the_claim_verdict_follows_the_reachable_fractions(bad, good, verdict):
    assert claim_verdict(_counts(*bad), _counts(*good)) == verdict


def _record(trial, outcome, side, arm, x_axis, grasp="top", p_WO=(0.6, -0.2, 1.0)):
    return {"trial": trial, "seed": 0, "object": "wrench", "grasp": grasp, "scenario": "pr2_tripod",
            "setting": "general", "holder": "tripod", "sensing": "realistic", "presentation": "wide",
            "p_WO": list(p_WO), "x_axis_W": x_axis, "approach_W": [0, 0, -1], "side": side, "arm": arm,
            "outcome": outcome, "reason": "", "perception_s": 0.01, "planning_s": 0.2,
            "grasp_done_after_pose_s": 3.0, "translation_error_mm": 1.0, "rotation_error_deg": 2.0,
            "estimate_error_mm": 2.0, "estimate_error_deg": 1.0, "looks": 0, "planning_scene": "depth",
            "planning_scene_s": 0.02, "obstacles": 10, "wall_time_s": 9.0}


def test_the_wide_report_counts_unreachable_other_arm_and_failures(tmp_path):
    records = [_record(1000, "success", "right", "right", [1, 0, 0]),
               _record(1001, "success", "right", "left", [1, 0, 0], p_WO=(0.7, -0.5, 1.2)),
               _record(1002, "unreachable", "left", None, [-1, 0, 0], p_WO=(0.8, 0.5, 0.8)),
               _record(1003, "collision", "left", "left", [0, -1, 0]),
               _record(1004, "no_detection", "left", None, [-1, 0, 0]),
               _record(1005, "success", "right", "right", [0, 0, 1], grasp="side")]
    fields, body = summarise(records, tmp_path)
    wide = fields["wide"]
    assert fields["presentations"] == "wide" and fields["trials"] == 6
    assert wide["unreachable_both_arms"] == 1 and wide["failures"] == 2  # a collision, a missed detection
    assert wide["other_arm"] == {"trials": 1, "successes": 1}
    assert wide["top_grasp_by_heading"]["back"] == {"trials": 2, "reach_known": 1, "reachable": 0, "successes": 0}
    assert wide["top_grasp_by_heading"]["inward"]["reachable"] == 1
    assert wide["claim"]["verdict"] == "too few trials"
    assert (tmp_path / "wide_success.png").stat().st_size > 1000
    assert "Wide presentations" in body and "wide_success.png" in body


def test_wide_presentations_are_refused_where_a_pipeline_has_none(tmp_path, capsys):
    assert main(["reproduce", "pose-class", "--presentations", "wide", "--out", str(tmp_path)]) == 2
    assert "--presentations wide: pose-class offers paper" in capsys.readouterr().err


def test_a_wide_trial_records_where_the_object_was_and_which_way_it_pointed():
    spec = wide_design()[1]  # the hand presents the wrench for a top grasp
    record = run_trial(spec, 3, shipped_grasps()).record()
    assert record["presentation"] == "wide" and record["side"] in ("right", "left")
    assert (record["side"] == "right") == (record["p_WO"][1] < 0)
    assert np.linalg.norm(record["x_axis_W"]) == pytest.approx(1.0, abs=1e-3)
    assert np.linalg.norm(record["approach_W"]) == pytest.approx(1.0, abs=1e-3)
