"""``drake-grasp bench``: performance figures, each beside a baseline run in the same process: the stations'
real-time factor with cameras on against off, and campaign throughput against worker count."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from drake_grasp.errors import UserError
from drake_grasp.experiments.campaign import RECORDS, load_records
from drake_grasp.experiments.pipelines import DesignOptions, names, pipeline
from drake_grasp.experiments.report import markdown_table
from drake_grasp.experiments.reproduce import TIMING_FIELDS, run_reproduce
from drake_grasp.progress import progress
from drake_grasp.scenarios.scenario import Scenario, load_scenario, shipped_scenarios
from drake_grasp.scenarios.station import build_station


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
        run_reproduce(name, folder, trials, seed=0, resume=False, workers=k)
        wall = time.perf_counter() - start
        done = load_records(folder / RECORDS, design)
        records = [{key: v for key, v in done[spec.trial].items() if key not in TIMING_FIELDS} for spec in design]
        baseline = baseline or (wall, records)
        rows.append({"workers": k, "trials": trials, "wall_s": round(wall, 2),
                     "trials_per_minute": round(60.0 * trials / wall, 2), "speedup": round(baseline[0] / wall, 3),
                     "records_match": records == baseline[1]})
    return rows


def run_bench(suite: str = "all", duration: float = 2.0, campaign_trials: int = 4,
              campaign_workers: list[int] | None = None, out: Path = Path("out/bench")) -> tuple[dict[str, Any], str]:
    """The benchmarks of ``suite`` (all, stations, campaign); returns report fields and markdown."""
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
    if suite in ("all", "campaign"):
        rows = campaign_rows(campaign_trials, campaign_workers or [1, 2], out)
        fields["campaign"] = rows
        body += (("\n" if body else "") + f"`reproduce trained-grasp --trials {campaign_trials} --workers K` "
                 f"({os.cpu_count()} CPUs), from start-up to report:\n\n"
                 + markdown_table(["workers", "wall (s)", "trials a minute", "speed-up", "same records"],
                                  [[r["workers"], r["wall_s"], r["trials_per_minute"], r["speedup"],
                                    r["records_match"]] for r in rows]))
    return fields, body
