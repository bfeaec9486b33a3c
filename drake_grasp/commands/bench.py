"""``drake-grasp bench``: performance figures, each beside a baseline run in the same process: the stations'
real-time factor with cameras on against off, campaign throughput against worker count, pose-class's
perception (the MPCNN a crop on one thread, the colour-dictionary segmentation a frame, against K-means on the
frame), and grasp-rectangle's shipped compact model (forward pass plus decoding a frame) against a
GR-ConvNet-sized network on the same input."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from drake_grasp.campaigns.campaign import RECORDS, load_records
from drake_grasp.campaigns.report import markdown_table, median, profile_fields
from drake_grasp.commands.reproduce import TIMING_FIELDS, run_reproduce
from drake_grasp.errors import UserError
from drake_grasp.pipelines.registry import names, pipeline
from drake_grasp.profiling import PARTS
from drake_grasp.progress import progress
from drake_grasp.scenarios.scenario import Scenario, load_scenario, shipped_scenarios
from drake_grasp.scenarios.station import build_station
from drake_grasp.trials.experiment import DesignOptions


def realtime_factor(scenario: Scenario, duration: float) -> float:
    """Simulated seconds per wall-clock second over ``duration`` (no Meshcat)."""
    simulator, _ = build_station(scenario).simulator()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    return duration / (time.perf_counter() - start)


def station_rows(duration: float) -> list[dict[str, Any]]:
    """Real-time factor of every shipped station with its cameras on and off."""
    rows = []
    for name, path in progress(shipped_scenarios().items(), desc="stations", unit="station"):
        with_cameras = realtime_factor(load_scenario(path), duration)
        bare = load_scenario(path)
        cameras = {n: {"fps": c.fps, "width": c.width, "height": c.height} for n, c in bare.cameras.items()}
        bare.cameras = {}
        without = realtime_factor(bare, duration)
        rows.append({"scenario": name, "cameras": cameras, "realtime_factor_cameras_on": round(with_cameras, 3),
                     "realtime_factor_cameras_off": round(without, 3),
                     "ratio_on_to_off": round(with_cameras / without, 3)})
    return rows


def campaign_rows(trials: int, workers: list[int], out: Path) -> list[dict[str, Any]]:
    """``reproduce trained-grasp --trials N --workers K`` for each K (cold: processes and diagrams built
    inside the measurement, after a one-trial warm-up run of the machine): trials a minute, the speed-up over
    the first K, and whether the records match the first K's apart from timings."""
    if trials < 1:
        raise UserError(f"--campaign-trials must be at least 1 (got {trials})")
    name = names(with_experiment=True)[0]
    design = pipeline(name).load_or_fail("bench").design(DesignOptions(trials=trials))
    # One trial first in a throwaway process, so that no configuration pays for the machine's cold caches
    # (model files, shader caches) on the others' behalf.
    subprocess.run([sys.executable, "-m", "drake_grasp", "reproduce", name, "--trials", "1",
                    "--out", str(out / "campaign_warm_up")], check=True, capture_output=True)
    rows, baseline = [], None
    for k in workers:
        folder = out / f"campaign_workers_{k}"
        start = time.perf_counter()
        run_reproduce(name, folder, trials=trials, seed=0, workers=k)
        wall = time.perf_counter() - start
        done = load_records(folder / RECORDS, design)
        records = [{key: v for key, v in done[spec.trial].items() if key not in TIMING_FIELDS} for spec in design]
        baseline = baseline or (wall, records)
        rows.append({"workers": k, "trials": trials, "wall_s": round(wall, 2),
                     "trials_per_minute": round(60.0 * trials / wall, 2), "speedup": round(baseline[0] / wall, 3),
                     "records_match": records == baseline[1]})
    return rows


def trial_rows(trials: int, out: Path) -> list[dict[str, Any]]:
    """Each pipeline's first ``trials`` trials (``reproduce P --trials N``, one worker, realistic sensing): the
    medians of where each trial's wall time went (``profile_s``), its simulated time, and the wall time against
    its physics alone."""
    if trials < 1:
        raise UserError(f"--trials must be at least 1 (got {trials})")
    rows = []
    for name in progress(names(with_experiment=True), desc="pipelines", unit="pipeline"):
        folder = out / f"trials_{name}"
        run_reproduce(name, folder, trials=trials, seed=0)
        records = [r for r in load_records(folder / RECORDS, pipeline(name).load_or_fail("bench").design(
            DesignOptions(trials=trials))).values() if r.get("profile_s")]
        parts = profile_fields(records)
        wall, physics = median([r["wall_time_s"] for r in records]), parts["physics"]
        rows.append({"pipeline": name, "trials": len(records), "wall_s": wall,
                     "sim_s": median([r["sim_time_s"] for r in records]), "profile_s": parts,
                     "wall_over_physics": round(wall / physics, 2) if physics else None})
    return rows


def pose_class_rows(repeats: int = 200) -> dict[str, Any]:
    """Median milliseconds: the MPCNN's forward pass on one 46x46 crop (one thread), the segmentation of a
    rendered 640x480 ``lwa4d_table`` frame (a dictionary fitted on its own object and background), and
    ``cv2.kmeans`` (m = 30) on that frame, the baseline the dictionary replaces."""
    import cv2
    import torch

    from drake_grasp.learning.models.mpcnn import MPCNN
    from drake_grasp.perception.segmentation import ColourDictionary, segment

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        net = MPCNN().eval()
        crop = torch.randn(1, 1, 46, 46)
        with torch.no_grad():
            mpcnn = _median_ms(lambda: net(crop), repeats)
    finally:
        torch.set_num_threads(threads)
    station = build_station(load_scenario("lwa4d_table"))
    context = station.diagram.CreateDefaultContext()
    camera = next(iter(station.cameras))
    images = station.render(camera, context, ("rgb", "label"))
    rgb, label = images["rgb"], images["label"]
    box = station.plant.GetBodyByName("body", station.plant.GetModelInstanceByName("box")).index()
    ys, xs = np.nonzero(label == int(box))
    crop_box = rgb[ys.min():ys.max() + 1, xs.min():xs.max() + 1]
    dictionary = ColourDictionary.fit([crop_box], [rgb[:100, :100], rgb[-100:, -100:], rgb[:100, -100:]])
    segmentation = _median_ms(lambda: segment(rgb, dictionary), max(20, repeats // 10))
    pixels = rgb.reshape(-1, 3).astype(np.float32)
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 20, 1.0)
    kmeans = _median_ms(lambda: cv2.kmeans(pixels, 30, None, criteria, 1, cv2.KMEANS_PP_CENTERS), 3)
    return {"mpcnn_ms_per_crop_one_thread": round(mpcnn, 3), "segmentation_ms_per_frame": round(segmentation, 2),
            "kmeans_ms_per_frame": round(kmeans, 1), "segments_found": len(segment(rgb, dictionary))}


def grasp_rectangle_rows(repeats: int = 50) -> dict[str, Any]:
    """Median milliseconds of the forward pass plus decoding of the shipped compact grasp-rectangle model and of a
    GR-ConvNet-sized network (1.9 M weights, the same 224x224x4 input and decoding), on the ``arm5_bench``
    overhead camera's rendered frame, both on the predictor's torch threads (one) and timed in turn in each
    repeat so that a busy machine slows both alike; the ratio compact / GR-ConvNet-sized; and the input's
    preparation."""
    import torch

    from drake_grasp.learning.models.rectangle_nets import grconvnet_sized, parameter_count
    from drake_grasp.learning.models.rectangle_predictor import SHIPPED, RectanglePredictor, load_predictor
    from drake_grasp.pipelines.grasp_rectangle.trial import CAMERA, SCENARIO

    compact = load_predictor(SHIPPED, top_k=1)
    reference = RectanglePredictor(grconvnet_sized(), compact.geometry, top_k=1)
    station = build_station(load_scenario(SCENARIO))
    context = station.diagram.CreateDefaultContext()
    images = station.render(CAMERA, context, ("rgb", "depth"))
    rgb, depth, focal = images["rgb"], images["depth"], station.camera_model(CAMERA, context).fx
    x, _ = compact.prepare(rgb, depth, focal)
    times: dict[str, list[float]] = {"compact": [], "reference": []}
    for predictor in (compact, reference):
        predictor.infer(x)
    for _ in range(repeats):
        for name, predictor in (("compact", compact), ("reference", reference)):
            start = time.perf_counter()
            predictor.infer(x)
            times[name].append(time.perf_counter() - start)
    prepare = _median_ms(lambda: compact.prepare(rgb, depth, focal), repeats)
    compact_ms, reference_ms = (1000.0 * float(np.median(times[k])) for k in ("compact", "reference"))
    return {"compact_ms": round(compact_ms, 2), "grconvnet_sized_ms": round(reference_ms, 2),
            "ratio": round(compact_ms / reference_ms, 3), "prepare_ms": round(prepare, 2),
            "compact_parameters": parameter_count(compact.net), "grconvnet_sized_parameters": parameter_count(
                reference.net), "input": list(x.shape[1:]), "threads": compact.threads or torch.get_num_threads()}


def _median_ms(run, repeats: int) -> float:
    run()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return 1000.0 * float(np.median(times))


def run_bench(suite: str = "all", *, duration: float = 2.0, campaign_trials: int = 4,
              campaign_workers: list[int] | None = None, out: Path = Path("out/bench")) -> tuple[dict[str, Any], str]:
    """The benchmarks of ``suite`` (all, stations, trials, campaign, pose-class, grasp-rectangle); returns report
    fields and markdown."""
    fields: dict[str, Any] = {}
    body = ""
    if suite in ("all", "stations"):
        rows = station_rows(duration)
        fields |= {"duration_s": duration, "stations": rows}
        body += (f"Real-time factor of each shipped station over {duration} s of simulation "
                 "(MultibodyPlant SAP, 1 ms step, the scenario's contact model), cameras rendering at their fps vs. none:\n\n"
                 + markdown_table(["scenario", "RTF cameras on", "RTF cameras off", "ratio"],
                                  [[r["scenario"], r["realtime_factor_cameras_on"], r["realtime_factor_cameras_off"],
                                    r["ratio_on_to_off"]] for r in rows]))
    if suite in ("all", "pose-class"):
        row = pose_class_rows()
        fields["pose_class"] = row
        body += (("\n" if body else "") + "pose-class perception (median, this machine):\n\n"
                 + markdown_table(["MPCNN, one crop, one thread (ms)", "segmentation, 640x480 (ms)",
                                   "K-means on the frame (ms)"],
                                  [[row["mpcnn_ms_per_crop_one_thread"], row["segmentation_ms_per_frame"],
                                    row["kmeans_ms_per_frame"]]]))
    if suite in ("all", "grasp-rectangle"):
        row = grasp_rectangle_rows()
        fields["grasp_rectangle"] = row
        body += (("\n" if body else "") + f"grasp-rectangle model, forward pass plus decoding of one "
                 f"{'x'.join(map(str, row['input']))} input (median, this machine, {row['threads']} threads):\n\n"
                 + markdown_table(["compact (ms)", "GR-ConvNet-sized (ms)", "ratio", "compact weights",
                                   "GR-ConvNet-sized weights", "input preparation (ms)"],
                                  [[row["compact_ms"], row["grconvnet_sized_ms"], row["ratio"],
                                    row["compact_parameters"], row["grconvnet_sized_parameters"],
                                    row["prepare_ms"]]]))
    if suite in ("all", "trials"):
        rows = trial_rows(campaign_trials, out)
        fields["trials"] = rows
        body += (("\n" if body else "") + f"Where a trial's wall time goes (median seconds over each pipeline's first "
                 f"{campaign_trials} trials, one worker, realistic sensing; `profile_s` of the records):\n\n"
                 + markdown_table(["pipeline", "wall", "simulated", *PARTS, "wall / physics"],
                                  [[r["pipeline"], r["wall_s"], r["sim_s"], *(r["profile_s"][p] for p in PARTS),
                                    r["wall_over_physics"]] for r in rows]))
    if suite in ("all", "campaign"):
        rows = campaign_rows(campaign_trials, campaign_workers or [1, 2], out)
        fields["campaign"] = rows
        body += (("\n" if body else "") + f"`reproduce trained-grasp --trials {campaign_trials} --workers K` "
                 f"({os.cpu_count()} CPUs), from start-up to report:\n\n"
                 + markdown_table(["workers", "wall (s)", "trials a minute", "speed-up", "same records"],
                                  [[r["workers"], r["wall_s"], r["trials_per_minute"], r["speedup"],
                                    r["records_match"]] for r in rows]))
    return fields, body
