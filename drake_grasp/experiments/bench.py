"""``drake-grasp bench``: performance figures, each beside a baseline run in the same process."""

from __future__ import annotations

import time
from typing import Any

from drake_grasp.experiments.report import markdown_table
from drake_grasp.progress import progress
from drake_grasp.scenarios.scenario import Scenario, load_scenario, shipped_scenarios
from drake_grasp.scenarios.station import build_station


def realtime_factor(scenario: Scenario, duration: float) -> float:
    """Simulated seconds per wall-clock second over ``duration`` (no Meshcat)."""
    simulator, _ = build_station(scenario).simulator()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    return duration / (time.perf_counter() - start)


def run_bench(duration: float = 2.0) -> tuple[dict[str, Any], str]:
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
    body = (f"Real-time factor of each shipped station over {duration} s of simulation "
            "(MultibodyPlant SAP, 1 ms step, point contact), cameras rendering at their fps vs. none:\n\n"
            + markdown_table(["scenario", "RTF cameras on", "RTF cameras off", "ratio"],
                             [[r["scenario"], r["realtime_factor_cameras_on"], r["realtime_factor_cameras_off"],
                               r["ratio_on_to_off"]] for r in rows]))
    return {"duration_s": duration, "stations": rows}, body
