"""``drake-grasp eval-pose``: pose estimation scored against the simulator's ground truth.

Each trial places one object at a random pose in the PR2 head camera's view (the distribution of
:mod:`drake_grasp.commands.pose_scenes`), picks one of the station's three lights, renders, and runs the
estimator on the colour image, the depth image and the calibrated camera alone; the ground-truth pose
is used only to score. Optionally the depth image first gets Kinect-like noise.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.geometry import Box, Cylinder, Sphere
from pydrake.multibody.parsing import AddModel, ModelDirective

from drake_grasp.assets.objects import write_planar_object
from drake_grasp.campaigns.report import markdown_table
from drake_grasp.catalogue import COVER_LIFT, objects_seen_by, perception_methods
from drake_grasp.commands.pose_scenes import sample_pose
from drake_grasp.errors import UserError
from drake_grasp.io import atomic_write_text, write_png
from drake_grasp.perception.drawing import draw_frame
from drake_grasp.perception.methods import PoseMethod, make_method
from drake_grasp.perception.sensing import kinect_noise
from drake_grasp.poses import pose_error
from drake_grasp.progress import progress
from drake_grasp.scenarios.scenario import load_scenario
from drake_grasp.scenarios.station import Station, build_station
from drake_grasp.visualization.plots import histogram

SCENARIO = "pr2_workspace"
LIGHTS = ("head", "head_dim", "head_side")  # cameras on the same head frame, each with its own light


@dataclass
class TrialRecord:
    trial: int
    object: str
    light: str
    depth_noise: bool
    valid: bool
    reason: str
    translation_error_mm: float | None
    rotation_error_deg: float | None
    latency_ms: float


def half_extents(station: Station, body) -> np.ndarray:
    """Half the size of the body's bounding box, symmetric about its frame (from its collision shapes)."""
    inspector = station.scene_graph.model_inspector()
    extent = np.zeros(3)
    for geometry in station.plant.GetCollisionGeometriesForBody(body):
        shape = inspector.GetShape(geometry)
        X_BG = inspector.GetPoseInFrame(geometry)
        if isinstance(shape, Box):
            local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * shape.size() / 2
        elif isinstance(shape, Cylinder):
            r, h = shape.radius(), shape.length()
            local = np.array([[sx * r, sy * r, sz * h / 2] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        elif isinstance(shape, Sphere):
            local = np.vstack([np.eye(3), -np.eye(3)]) * shape.radius()
        else:
            continue
        extent = np.maximum(extent, np.abs(X_BG.multiply(local.T)).max(axis=1))
    if not np.all(extent > 0):
        raise UserError(f"object '{body.model_instance()}' has no box, cylinder or sphere collision shapes")
    return extent


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"median": None, "p95": None, "max": None}
    v = np.asarray(values)
    return {"median": round(float(np.median(v)), 3), "p95": round(float(np.percentile(v, 95)), 3),
            "max": round(float(v.max()), 3)}


def summarise(records: list[TrialRecord]) -> dict[str, Any]:
    detected = [r for r in records if r.valid]
    latency = _stats([r.latency_ms for r in records])
    return {
        "trials": len(records),
        "detected": len(detected),
        "translation_error_mm": _stats([r.translation_error_mm for r in detected]),
        "rotation_error_deg": _stats([r.rotation_error_deg for r in detected]),
        "latency_ms": {"median": latency["median"], "p95": latency["p95"]},
    }


def _registered_method(out: Path, texture: Path, size: tuple[float, float]) -> tuple[PoseMethod, Path]:
    if not texture.is_file():
        raise UserError(f"{texture}: texture image not found")
    name = "registered_cover"
    method = make_method("homography", name, texture, size, plane_offset_m=COVER_LIFT)  # the rendered quad's lift
    sdf = write_planar_object(out / "registered", name, texture, *size)
    return method, sdf


def run_eval_pose(method_name: str, out: Path, *, trials: int, seed: int, objects: list[str] | None = None,
                  texture: Path | None = None, size: tuple[float, float] | None = None,
                  depth_noise: str = "none", annotated_frames: int = 4) -> tuple[dict[str, Any], str]:
    """Run the benchmark; returns the report's fields and its markdown body."""
    if trials < 1:
        raise UserError(f"--trials must be at least 1 (got {trials})")
    if depth_noise not in ("none", "kinect", "both"):
        raise UserError(f"--depth-noise must be none, kinect or both (got '{depth_noise}')")
    scenario = load_scenario(SCENARIO)
    if texture is not None:
        if size is None:
            raise UserError("--texture needs --size WIDTH HEIGHT (metres)")
        method, sdf = _registered_method(out, Path(texture), size)
        methods = [method]
        scenario.directives.append(ModelDirective(add_model=AddModel(file=f"file://{sdf.resolve()}", name=method.object_name)))
    else:
        names = objects or objects_seen_by(method_name)
        methods = [make_method(method_name, name) for name in names]
        if not methods:
            raise UserError(f"unknown method '{method_name}' (known: {', '.join(perception_methods())})")
    station = build_station(scenario, source=SCENARIO)
    context = station.diagram.CreateDefaultContext()
    station.initialize(context)
    plant, plant_context = station.plant, station.plant_context(context)
    variants = {"none": [False], "kinect": [True], "both": [False, True]}[depth_noise]

    records: list[TrialRecord] = []
    frames_dir = out / "frames"
    for index, method in enumerate(methods):
        if not plant.HasModelInstanceNamed(method.object_name):
            raise UserError(f"no object '{method.object_name}' in the {SCENARIO} station")
        body = plant.GetBodyByName("body", plant.GetModelInstanceByName(method.object_name))
        parked = plant.GetFreeBodyPose(plant_context, body)
        extents = half_extents(station, body)
        rng = np.random.default_rng([seed, index])
        for trial in progress(range(trials), desc=method.object_name, unit="trial"):
            light = LIGHTS[int(rng.integers(len(LIGHTS)))]
            camera = station.camera_model(light, context)
            X_WO = sample_pose(rng, camera, extents, planar=method.name == "homography")
            plant.SetFreeBodyPose(plant_context, body, X_WO)
            images = station.render(light, context)
            noise_rng = np.random.default_rng([seed, index, trial])
            for noisy in variants:
                depth = kinect_noise(images["depth"], noise_rng) if noisy else images["depth"]
                start = time.perf_counter()
                estimate = method.estimator.estimate(images["rgb"], depth, camera)
                latency = (time.perf_counter() - start) * 1000.0
                t_err = r_err = None
                if estimate.valid:
                    t, r = pose_error(estimate.X_WO, X_WO, method.symmetry)
                    t_err, r_err = round(t * 1000.0, 4), round(float(np.degrees(r)), 4)
                records.append(TrialRecord(trial, method.object_name, light, noisy, estimate.valid,
                                           estimate.reason, t_err, r_err, round(latency, 3)))
                if trial < annotated_frames:
                    image = method.annotate(images["rgb"], estimate, camera)
                    draw_frame(image, camera, X_WO, length=0.04, thickness=1)  # ground truth, thin
                    suffix = "_noisy" if noisy else ""
                    write_png(frames_dir / f"{method.object_name}_{trial:03d}{suffix}.png", image)
        plant.SetFreeBodyPose(plant_context, body, parked)

    atomic_write_text(out / "trials.jsonl", "".join(json.dumps(asdict(r)) + "\n" for r in records))
    return _report(method_name, records, variants, out, depth_noise)


def _report(method_name: str, records: list[TrialRecord], variants: list[bool], out: Path, depth_noise: str
            ) -> tuple[dict[str, Any], str]:
    main = [r for r in records if r.depth_noise == variants[0]]
    objects = sorted({r.object for r in records})
    fields: dict[str, Any] = {"method": method_name, "depth_noise": depth_noise == "kinect", **summarise(main)}
    fields["per_object"] = [{"object": o, **summarise([r for r in main if r.object == o])} for o in objects]
    if len(variants) == 2:
        noisy = [r for r in records if r.depth_noise]
        fields["with_depth_noise"] = {**summarise(noisy),
                                      "per_object": [{"object": o, **summarise([r for r in noisy if r.object == o])}
                                                     for o in objects]}
    for quantity, label in (("translation_error_mm", "translation error (mm)"), ("rotation_error_deg", "rotation error (deg)")):
        series = {f"{o}{' (Kinect noise)' if noisy else ''}": [getattr(r, quantity) for r in records
                                                                if r.object == o and r.valid and r.depth_noise == noisy]
                  for o in objects for noisy in variants}
        histogram(out / f"{quantity}.png", series, label)
    failures = {}
    for r in records:
        if not r.valid:
            failures[r.reason] = failures.get(r.reason, 0) + 1
    rows = []
    for label, subset in [("", main)] + ([("Kinect noise", [r for r in records if r.depth_noise])]
                                          if len(variants) == 2 else []):
        for o in objects:
            s = summarise([r for r in subset if r.object == o])
            rows.append([o, label or ("Kinect noise" if depth_noise == "kinect" else "exact"), s["trials"], s["detected"],
                         s["translation_error_mm"]["median"], s["translation_error_mm"]["p95"],
                         s["rotation_error_deg"]["median"], s["rotation_error_deg"]["p95"],
                         s["latency_ms"]["median"], s["latency_ms"]["p95"]])
    body = (f"Method **{method_name}**: random poses in the PR2 head camera's view (0.5-1.2 m, three lights; "
            "see `drake_grasp/commands/pose_scenes.py`), scored against the simulator's ground truth. "
            "Latency is the estimator alone on one 640x480 frame.\n\n"
            + markdown_table(["object", "depth", "trials", "detected", "trans. median (mm)", "trans. p95 (mm)",
                              "rot. median (deg)", "rot. p95 (deg)", "latency median (ms)", "latency p95 (ms)"], rows)
            + ("\nMissed detections: " + ", ".join(f"{n} x {reason}" for reason, n in failures.items()) + "\n"
               if failures else "\nNo missed detections.\n")
            + "\nHistograms: `translation_error_mm.png`, `rotation_error_deg.png`; annotated frames: `frames/` "
              "(estimate thick, ground truth thin); per-trial records: `trials.jsonl`.\n")
    return fields, body
