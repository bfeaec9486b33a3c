"""``drake-grasp demo``: each pipeline's station simulated with its cameras, frames and a recording.

Until the grasping pipelines land, the demo tours the stations a pipeline runs on: it renders every
camera, records the simulation for Meshcat and reports what it measured (no grasp trials yet).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydrake.geometry import Meshcat

from drake_grasp.experiments.report import markdown_table
from drake_grasp.experiments.scene import run_scene
from drake_grasp.progress import progress

PIPELINE_SCENARIOS = {
    "trained-grasp": ["pr2_tripod", "pr2_hand"],
    "pose-class": ["lwa4d_table"],
    "grasp-rectangle": ["arm5_bench"],
}


def run_demo(pipeline: str, out: Path, duration: float = 1.0, meshcat: Meshcat | None = None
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
