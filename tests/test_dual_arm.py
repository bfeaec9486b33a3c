"""Dual-arm trained grasping: two tools in view at once, both arms planned together."""

import numpy as np

from drake_grasp.grasping.taught import load_taught_grasps
from drake_grasp.paths import models_root
from drake_grasp.pipelines.trained_grasp.dual_arm import HOLDERS, dual_design, run_dual_trial
from drake_grasp.pipelines.trained_grasp.trial import CAMERA, TrialRun, held_objects_rig, look_at, present
from drake_grasp.poses import pose_error


def test_each_marker_estimator_finds_its_own_tool_among_two():
    rig = held_objects_rig(HOLDERS, ("wrench", "screwdriver"), "pr2_dual")
    grasps = load_taught_grasps(models_root() / "grasps")
    found = 0
    for seed in range(3):
        trial = TrialRun(rig.trial)
        look_at(rig.station, trial.context, "both")
        rng = np.random.default_rng(seed)
        X_WO = [present(rig, trial, 0, rng, "wrench", "right", grasps[("wrench", "top", "right")].X_OG, (0.1, 0.22)),
                present(rig, trial, 1, rng, "screwdriver", "left", grasps[("screwdriver", "top", "left")].X_OG,
                        (0.1, 0.22))]
        rig.station.initialize(trial.context)
        images = rig.station.render(CAMERA, trial.context)
        camera = rig.station.camera_model(CAMERA, trial.context)
        for method, X in zip(rig.methods, X_WO):
            estimate = method.estimator.estimate(images["rgb"], images["depth"], camera)
            if estimate.valid:  # a hand may hide a marker; what is found must be the right tool
                assert pose_error(estimate.X_WO, X)[0] < 0.002
                found += 1
    assert found >= 4


def test_a_dual_arm_trial_grasps_both_objects():
    grasps = load_taught_grasps(models_root() / "grasps")
    spec = dual_design(1)[0]
    result = run_dual_trial(spec, 11, grasps)
    record = result.record()
    assert record["setting"] == "dual-arm" and record["scenario"] == "pr2_dual" and record["arm"] == "both"
    assert result.outcome == "success", result.reason
    assert result.translation_error_mm < 10 and result.rotation_error_deg < 10


def test_arms_whose_lifts_meet_are_planned_with_the_first_standing_lifted():
    """Seed 20270226's trial 77 (0.6.2, tuned on): planned with the first arm standing at its grasp or its
    pre-grasp, the two grippers' lifts met (1.2 mm apart together); with it standing where its lift ends, the
    second arm's lift keeps clear of it and both objects are held."""
    grasps = load_taught_grasps(models_root() / "grasps")
    spec = dual_design(1, first_index=77)[0]
    result = run_dual_trial(spec, 20270226, grasps)
    assert result.outcome == "success", result.reason
    assert result.standing == "lift" and result.record()["standing"] == "lift"
