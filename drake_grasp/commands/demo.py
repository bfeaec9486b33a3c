"""``drake-grasp demo``: the main job on the embedded defaults, for any registered pipeline.

A pipeline with an experiment runs its demo trials end to end (shipped models, weights and taught grasps,
vision, planning, physics) with a Meshcat recording and annotated frames per trial, and writes the trial
diagram's Graphviz (``diagram.dot``); one whose experiment has not landed yet tours its stations instead:
every camera rendered, the simulation recorded, what was measured reported.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Any

from pydrake.geometry import Meshcat

from drake_grasp.campaigns.campaign import run_campaign
from drake_grasp.campaigns.report import markdown_table
from drake_grasp.commands.scene import run_scene
from drake_grasp.errors import UserError
from drake_grasp.io import atomic_write_text
from drake_grasp.pipelines.registry import Pipeline, pipeline
from drake_grasp.progress import progress
from drake_grasp.trials.experiment import SENSING, TrialOptions


def run_demo(name: str, out: Path, *, trials: int | None = None, seed: int = 0, meshcat: Meshcat | None = None,
             workers: int = 1, backend: str = "local", resume: bool = False, sensing: str = "realistic"
             ) -> tuple[dict[str, Any], str]:
    """Run the pipeline's demo; returns report fields and the report's markdown body."""
    entry = pipeline(name)
    experiment = entry.load()
    if experiment is None:
        return _station_tour(entry, out, meshcat=meshcat)
    trials = entry.demo_trials if trials is None else trials
    if trials < 1:
        raise UserError(f"--trials must be at least 1 (got {trials})")
    if sensing not in SENSING:
        raise UserError(f"--sensing must be one of {', '.join(SENSING)} (got '{sensing}')")
    if meshcat is not None and (workers > 1 or backend != "local"):
        raise UserError("--meshcat shows the trials of this process: use it with --workers 1 --backend local")
    options = TrialOptions(seed=seed, sensing=sensing, keep_files=True, live=meshcat)
    specs = experiment.demo_design(trials)
    records = run_campaign(partial(experiment.trial, options=options), specs, out,
                           partial(experiment.failed, seed=seed, sensing=sensing), workers=workers, backend=backend, resume=resume,
                           expect={"seed": seed, "sensing": sensing})
    atomic_write_text(out / "diagram.dot", experiment.diagram_dot(specs[0], sensing))
    fields, body = experiment.report(records, out)
    return ({"pipeline": name, "sensing": sensing, **fields},
            body + "\nThe trial diagram (perception, grasp transform, IK, trajectory optimisation, trajectory "
                   "source, planner, station): `diagram.dot` (Graphviz).\n")


def _station_tour(entry: Pipeline, out: Path, duration: float = 1.0, meshcat: Meshcat | None = None
                  ) -> tuple[dict[str, Any], str]:
    """Simulate the pipeline's stations; returns report fields and the report's markdown body."""
    stations = []
    for i, scenario in enumerate(progress(entry.scenarios, desc="stations", unit="station")):
        recording = out / ("recording.html" if i == 0 else f"recording_{scenario}.html")
        result = run_scene(scenario, frames_dir=out / "frames", recording=recording, duration=duration,
                           frame_prefix=f"{scenario}_", meshcat=meshcat)
        stations.append({"scenario": scenario, "realtime_factor": round(result.realtime_factor, 3),
                         "sim_time_s": duration, "cameras": result.cameras, "models": result.models})
    fields = {
        "pipeline": entry.name, "trials": 0, "successes": 0, "rows": [], "outcomes": {},
        "timing_s": {"perception_median": None, "planning_median": None, "trial_wall_median": None},
        "stations": stations,
    }
    body = (f"Pipeline **{entry.name}**: grasp trials are not implemented yet; this run simulated its "
            f"stations for {duration} s each with every camera rendering.\n\n"
            + markdown_table(["scenario", "models", "cameras", "real-time factor"],
                             [[s["scenario"], ", ".join(s["models"]), ", ".join(s["cameras"]),
                               s["realtime_factor"]] for s in stations])
            + "\nFrames: `frames/<scenario>_<camera>_{color,depth,label}.png`; recording of the first "
              "station: `recording.html`, of the others: `recording_<scenario>.html`.\n")
    return fields, body
