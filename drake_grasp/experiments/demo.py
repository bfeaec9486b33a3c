"""``drake-grasp demo``: the main job on the embedded defaults.

``trained-grasp`` runs grasp trials end to end (shipped taught grasps, vision, planning, physics) with a
Meshcat recording per trial; the pipelines that have not landed yet tour their stations instead: every
camera rendered, the simulation recorded, what was measured reported.
"""

from __future__ import annotations

from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat

from drake_grasp.errors import UserError
from drake_grasp.experiments.campaign import Output, run_campaign
from drake_grasp.experiments.report import markdown_table
from drake_grasp.experiments.reproduce import failed_trial, summarise
from drake_grasp.experiments.scene import run_scene
from drake_grasp.experiments.trained_grasp import TrialSpec, run_trial
from drake_grasp.grasping.taught import TaughtGrasp, load_taught_grasps
from drake_grasp.paths import models_root
from drake_grasp.progress import progress

PIPELINE_SCENARIOS = {
    "pose-class": ["lwa4d_table"],
    "grasp-rectangle": ["arm5_bench"],
}


DEMO_TRIALS = [TrialSpec(0, "wrench", "side", "tripod", "right"), TrialSpec(1, "screwdriver", "top", "hand", "right"),
               TrialSpec(2, "sticker_book", "side", "tripod", "left")]


def run_demo(pipeline: str, out: Path, trials: int = 3, seed: int = 0, meshcat: Meshcat | None = None,
             workers: int = 1, backend: str = "local", resume: bool = False) -> tuple[dict[str, Any], str]:
    """Run the pipeline's demo; returns report fields and the report's markdown body."""
    if pipeline == "trained-grasp":
        return _trained_grasp_demo(out, trials, seed, meshcat, workers, backend, resume)
    return _station_tour(pipeline, out, meshcat=meshcat)


def demo_trial(spec: TrialSpec, seed: int, grasps: dict[tuple[str, str, str], TaughtGrasp],
               live: Meshcat | None = None) -> Output:
    """The campaign task of one demo trial: its record, Meshcat recording and frames."""
    meshcat = live or Meshcat()
    result = run_trial(spec, seed, grasps, keep_frames=True, meshcat=meshcat)
    files: dict[str, str | np.ndarray] = {
        "recording.html" if spec.trial == 0 else f"recording_{spec.trial}.html": meshcat.StaticHtml()}
    for name, image in result.frames.items():
        files[f"frames/trial{spec.trial}_{spec.object}_{name}.png"] = image
    return Output(result.record(), files)


def _trained_grasp_demo(out: Path, trials: int, seed: int, live: Meshcat | None, workers: int, backend: str,
                        resume: bool) -> tuple[dict[str, Any], str]:
    if trials < 1:
        raise UserError(f"--trials must be at least 1 (got {trials})")
    if live is not None and (workers > 1 or backend != "local"):
        raise UserError("--meshcat shows the trials of this process: use it with --workers 1 --backend local")
    grasps = load_taught_grasps(models_root() / "grasps")
    specs = [replace(DEMO_TRIALS[i % len(DEMO_TRIALS)], trial=i) for i in range(trials)]
    records = run_campaign(partial(demo_trial, seed=seed, grasps=grasps, live=live), specs, out,
                           partial(failed_trial, seed=seed), workers=workers, backend=backend, resume=resume,
                           expect={"seed": seed})
    return summarise(records, out)


def _station_tour(pipeline: str, out: Path, duration: float = 1.0, meshcat: Meshcat | None = None
                  ) -> tuple[dict[str, Any], str]:
    """Simulate the pipeline's stations; returns report fields and the report's markdown body."""
    stations = []
    for i, scenario in enumerate(progress(PIPELINE_SCENARIOS[pipeline], desc="stations", unit="station")):
        recording = out / ("recording.html" if i == 0 else f"recording_{scenario}.html")
        result = run_scene(scenario, frames_dir=out / "frames", recording=recording, duration=duration,
                           frame_prefix=f"{scenario}_", meshcat=meshcat)
        stations.append({"scenario": scenario, "realtime_factor": round(result.realtime_factor, 3),
                         "sim_time_s": duration, "cameras": result.cameras, "models": result.models})
    fields = {
        "pipeline": pipeline, "trials": 0, "successes": 0, "rows": [], "outcomes": {},
        "timing_s": {"perception_median": None, "planning_median": None, "trial_wall_median": None},
        "stations": stations,
    }
    body = (f"Pipeline **{pipeline}**: grasp trials are not implemented yet; this run simulated its "
            f"stations for {duration} s each with every camera rendering.\n\n"
            + markdown_table(["scenario", "models", "cameras", "real-time factor"],
                             [[s["scenario"], ", ".join(s["models"]), ", ".join(s["cameras"]),
                               s["realtime_factor"]] for s in stations])
            + "\nFrames: `frames/<scenario>_<camera>_{color,depth,label}.png`; recording of the first "
              "station: `recording.html`, of the others: `recording_<scenario>.html`.\n")
    return fields, body
