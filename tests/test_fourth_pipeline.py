"""A fourth pipeline, end to end through the public registry (``docs/new_pipeline.md``'s worked example).

The toy: the LWA 4D's table (``lwa4d_table``) with its box; a depth-only estimator (the table the most common
height of the deprojected points, the box the points above it: its top centre, its yaw the points' principal
axis); a top-down grasp across the box's short axis; success when the box ends 5 cm above where it started.
Only shared blocks: a pipeline never imports another.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.framework import Diagram

from drake_grasp.campaigns.report import experiment_fields, report_tail, write_report
from drake_grasp.commands.demo import run_demo
from drake_grasp.errors import UserError
from drake_grasp.grasping.targets import GraspTarget, GraspTargets, PlanFailure, PlanRequest
from drake_grasp.grasping.transforms import pregrasp_pose, top_down
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.detections import PoseEstimate
from drake_grasp.perception.drawing import draw_frame, draw_text
from drake_grasp.pipelines.registry import PIPELINES, Pipeline, register
from drake_grasp.planning.grasp_motion import GraspMotionOptions
from drake_grasp.planning.scene import PlanningScene
from drake_grasp.profiling import PARTS
from drake_grasp.scenarios.scenario import load_scenario, with_objects
from drake_grasp.scenarios.station import build_station
from drake_grasp.trials.rig import TrialRig, build_trial_rig
from drake_grasp.trials.runner import TrialFigures, TrialRun, conclude, timing_record
from drake_grasp.trials.skeleton import TrialExperiment

NAME, SCENARIO, ROBOT, ARM, CAMERA, OBJECT = "toy-top-down", "lwa4d_table", "lwa4d", "arm", "workspace", "box"
MOTION = GraspMotionOptions(pregrasp_distance=0.10, retreat=0.10, lift_height=0.10, approach_clearance=0.001)
WORKSPACE = ((-0.02, 0.36), (-0.24, 0.24))  # m, W xy: the table in front of the arm, where the estimator looks
PRESENT = ((0.08, 0.25), (-0.12, 0.12))  # m, table-top xy where the box is put, in reach and view
HALF_HEIGHT = 0.02  # m: the box (box.sdf, 11 x 4 x 4 cm) lying flat
FINGERTIP, GRASP_DEPTH, SQUEEZE = 0.03, 0.015, 0.01  # m: tool frame to fingertips, fingertips below the top, squeeze
LIFTED = 0.05  # m above its start: success


class AboveTable:
    """Depth only: the table the most common height, the object the points 1-15 cm above it in WORKSPACE."""

    def estimate(self, rgb: np.ndarray, depth: np.ndarray, camera: CameraModel) -> PoseEstimate:
        v, u = np.nonzero(np.isfinite(depth))
        p_W = camera.deproject(np.column_stack([u, v]), depth[v, u])
        counts, edges = np.histogram(p_W[:, 2], bins=np.arange(p_W[:, 2].min(), p_W[:, 2].max() + 0.01, 0.005))
        mode = edges[counts.argmax()]
        z_table = float(np.median(p_W[(p_W[:, 2] >= mode) & (p_W[:, 2] < mode + 0.005), 2]))
        (x0, x1), (y0, y1) = WORKSPACE
        height = p_W[:, 2] - z_table
        points = p_W[(height > 0.01) & (height < 0.15) & (p_W[:, 0] > x0) & (p_W[:, 0] < x1)
                     & (p_W[:, 1] > y0) & (p_W[:, 1] < y1)]
        if len(points) < 50:
            return PoseEstimate.invalid(f"nothing above the table ({len(points)} points)", table_z=z_table)
        mean = points[:, :2].mean(axis=0)
        axis = np.linalg.eigh(np.cov((points[:, :2] - mean).T))[1][:, 1]  # the long (principal) axis
        R_WO = RotationMatrix.MakeZRotation(np.arctan2(axis[1], axis[0]))
        local = (points[:, :2] - mean) @ R_WO.matrix()[:2, :2]  # along, across the long axis
        lo, hi = np.percentile(local, 1, axis=0), np.percentile(local, 99, axis=0)
        p_WO = np.append(mean + R_WO.matrix()[:2, :2] @ ((lo + hi) / 2), np.percentile(points[:, 2], 99))
        return PoseEstimate(valid=True, quality=1.0, X_WO=RigidTransform(R_WO, p_WO),
                            details={"length": float(hi[0] - lo[0]), "width": float(hi[1] - lo[1]),
                                     "table_z": z_table, "points": len(points)})


def annotate(rgb: np.ndarray, detection: PoseEstimate, camera: CameraModel, *, row: int = 0) -> np.ndarray:
    """The estimate's top-centre frame and a caption."""
    image = rgb.copy()
    if not detection.valid:
        return draw_text(image, f"toy: {detection.reason}", row)
    draw_frame(image, camera, detection.X_WO)
    yaw = np.degrees(RollPitchYaw(detection.X_WO.rotation()).yaw_angle())
    return draw_text(image, f"toy: top {detection.details['width'] * 100:.1f} cm wide, yaw {yaw:.0f} deg", row)


class TopDownTransform:
    """The estimate -> a top-down grasp across its short axis, fingertips GRASP_DEPTH below its top (either way
    round). The belief holds the robot as measured and no object: the planners leave the objects be."""

    def __init__(self, planning: PlanningScene):
        self._planning = planning
        planning.station.place_objects(planning.belief, (OBJECT,), {})

    def targets(self, request: PlanRequest, task: object) -> GraspTargets | PlanFailure:
        estimate: PoseEstimate = request.detections[0]  # the toy has no task: always the box
        self._planning.believe_robot(ROBOT, request.q_robot)
        X_WO = estimate.X_WO
        yaw = RollPitchYaw(X_WO.rotation()).yaw_angle()
        p_WG = X_WO.translation() + [0.0, 0.0, FINGERTIP - GRASP_DEPTH]
        close = max(0.0, estimate.details["width"] - SQUEEZE)
        alternatives = []
        for turn in (0.0, np.pi):
            X_WG = RigidTransform(top_down(yaw + turn, closing="across"), p_WG)  # across the long axis
            alternatives.append({ARM: GraspTarget(ARM, X_WG, pregrasp_pose(X_WG, MOTION.pregrasp_distance), OBJECT,
                                                  close_width=close)})
        return GraspTargets(self._planning.believed_positions(), [alternatives], preferred=ARM)


@cache
def toy_rig(sensing: str, meshcat: Meshcat | None = None) -> TrialRig:
    """The trial rig: the box re-added free in W (the scenario's sits on table::top), the camera as simulated."""
    scenario = with_objects(load_scenario(SCENARIO), (OBJECT,))
    scenario.sensing = sensing
    station = build_station(scenario, meshcat=meshcat, source=f"{SCENARIO} ({NAME})")
    camera = station.camera_model(CAMERA, station.diagram.CreateDefaultContext())
    planning = PlanningScene(station)
    return build_trial_rig(planning, robot=ROBOT, camera=CAMERA, estimators=[AboveTable()],
                           transform=TopDownTransform(planning), targets=(OBJECT,), motion=MOTION,
                           annotators=[annotate], calibration=camera)


@dataclass(frozen=True)
class ToySpec:
    """One trial (the box's pose comes from the seed and the trial index)."""

    trial: int
    object: str = OBJECT
    scenario: str = SCENARIO


@dataclass
class ToyResult(TrialFigures):
    """One trial's outcome and figures (conclude sets outcome, reason, lift_mm, frames, wall_time_s)."""

    spec: ToySpec
    seed: int
    sensing: str
    outcome: str = "planning_failed"
    reason: str = ""
    lift_mm: float | None = None
    estimate_error_mm: float | None = None  # the top centre's distance from the truth
    estimate_error_deg: float | None = None  # the yaw's error, modulo the box's half turn

    def record(self) -> dict[str, Any]:
        own = ("seed", "sensing", "outcome", "reason", "lift_mm", "estimate_error_mm", "estimate_error_deg",
               "perception_s", "planning_s")
        return {"trial": self.spec.trial, "object": self.spec.object, "grasp": "top", "scenario": self.spec.scenario,
                "arm": ARM, **{k: getattr(self, k) for k in own}, **timing_record(self)}


def run_toy_trial(spec: ToySpec, seed: int, sensing: str, keep_frames: bool, meshcat: Meshcat | None) -> ToyResult:
    """Present the box (ground truth: presentation and scoring only), run, score the lift."""
    start, rig = time.perf_counter(), toy_rig(sensing, meshcat)
    station, rng = rig.station, np.random.default_rng([seed, spec.trial])
    trial = TrialRun(rig, (seed, spec.trial))
    X_WT = station.fixture_top(trial.context, "table")
    xy = [rng.uniform(*PRESENT[0]), rng.uniform(*PRESENT[1])]
    yaw = rng.uniform(-np.pi, np.pi)
    X_WO = X_WT @ RigidTransform(RotationMatrix.MakeZRotation(yaw), [*xy, HALF_HEIGHT])
    station.place_objects(trial.context, (OBJECT,), {OBJECT: X_WO})
    outcome = trial.run(station.robots[ROBOT].home, [], keep_frames, max_time=30.0)
    result = ToyResult(spec, seed, sensing, planning_s=outcome.status.planning_wall_s)
    if outcome.status.estimates and outcome.status.estimates[0].valid:
        seen = outcome.status.estimates[0]
        result.perception_s = seen.details.get("latency_s")
        p_top = X_WO.translation() + [0.0, 0.0, HALF_HEIGHT]
        result.estimate_error_mm = float(np.linalg.norm(seen.X_WO.translation() - p_top) * 1000.0)
        turn = (np.degrees(RollPitchYaw(seen.X_WO.rotation()).yaw_angle() - yaw) + 90.0) % 180.0 - 90.0
        result.estimate_error_deg = abs(float(turn))
    plant = station.plant
    body = plant.GetBodyByName("body", plant.GetModelInstanceByName(OBJECT))

    def score() -> dict[str, Any]:
        lift = float(body.EvalPoseInWorld(station.plant_context(trial.context)).translation()[2] - X_WO.translation()[2])
        if outcome.contact is not None:
            return {"outcome": "collision", "reason": str(outcome.contact), "lift_mm": lift * 1000.0}
        if lift <= LIFTED:
            return {"outcome": "dropped", "reason": f"the box ended {lift * 100:.1f} cm up", "lift_mm": lift * 1000.0}
        return {"outcome": "success", "reason": "", "lift_mm": lift * 1000.0}

    return conclude(result, outcome, score, started=start, keep_frames=keep_frames)


class ToyExperiment(TrialExperiment):
    """The toy on the shared experiment skeleton."""

    demo_trials = (ToySpec(0),)

    def paper_design(self) -> list[ToySpec]:
        return [ToySpec(i) for i in range(4)]

    def run_trial(self, spec: ToySpec, *, seed: int, sensing: str, keep_frames: bool = False,
                  meshcat: Meshcat | None = None) -> ToyResult:
        return run_toy_trial(spec, seed, sensing, keep_frames, meshcat)

    def error_result(self, spec: ToySpec, *, seed: int, sensing: str, reason: str) -> ToyResult:
        return ToyResult(spec, seed, sensing, "error", reason)

    def trial_diagram(self, spec: ToySpec, sensing: str) -> Diagram:
        return toy_rig(sensing).diagram

    def report(self, records: list[dict[str, Any]], out: Path) -> tuple[dict[str, Any], str]:
        successes = sum(r["outcome"] == "success" for r in records)
        rows = [{"object": OBJECT, "grasp": "top", "scenario": SCENARIO, "arm": ARM, "trials": len(records),
                 "successes": successes}]
        fields = experiment_fields("toy-top-down", records, rows)  # the fields every grasp experiment reports
        failures = [f"trial {r['trial']}: {r['outcome']} {r['reason']}" for r in records if r["outcome"] != "success"]
        return fields, (f"**{successes}/{len(records)}** boxes lifted {LIFTED * 100:.0f} cm.\n\n"
                        + report_tail(fields["timing_s"], failures))


EXPERIMENT = ToyExperiment()  # what the registry entry's "module:attribute" names


@pytest.fixture
def toy_pipeline() -> Iterator[Pipeline]:
    """The toy registered for one test, removed from the registry afterwards."""
    entry = register(Pipeline(NAME, "a toy: depth above the table, a top-down grasp", ROBOT, (SCENARIO,),
                              experiment=f"{__name__}:EXPERIMENT", demo_trials=1))
    try:
        yield entry
    finally:
        PIPELINES.pop(NAME, None)


def test_fourth_pipeline_runs_a_trial(toy_pipeline: Pipeline, tmp_path: Path) -> None:
    """The demo of a registered fourth pipeline writes every file a run writes, and the box is lifted."""
    started = time.perf_counter()
    fields, body = run_demo(NAME, tmp_path, trials=1, seed=0, sensing="ideal")
    report = write_report(tmp_path, "demo", 0, started, fields, body)
    for key in ("command", "seed", "version", "wall_time_s", "trials", "successes", "rows", "outcomes", "timing_s",
                "sensing", "estimate_error"):
        assert key in json.loads((tmp_path / "report.json").read_text()), key
    records = [json.loads(line) for line in (tmp_path / "trials.jsonl").read_text().splitlines()]
    assert len(records) == 1 and records[0]["outcome"]
    dot = (tmp_path / "diagram.dot").read_text()
    assert all(block in dot for block in ("perception_0", "grasp_transform", "ik", "planner", "contact_monitor"))
    assert (tmp_path / "frames" / "trial0_box_perceived.png").is_file()
    assert (tmp_path / "recording.html").is_file() and report["trials"] == 1
    assert records[0]["outcome"] == "success", records[0]
    # Where the trial's wall time went: six parts summing to it, the camera's render and the planning among them.
    profile_s = records[0]["profile_s"]
    assert tuple(profile_s) == PARTS and sum(profile_s.values()) == pytest.approx(records[0]["wall_time_s"], abs=0.01)
    assert profile_s["render"] > 0 and profile_s["perception"] > 0 and profile_s["planning"] > 0
    assert records[0]["sim_time_s"] > 1.0 and set(report["profile_s"]) == set(PARTS)


def test_registering_a_known_name_fails() -> None:
    """A name the registry knows is refused."""
    with pytest.raises(UserError, match="already registered"):
        register(Pipeline("pose-class", "again", "lwa4d", ("lwa4d_table",)))
