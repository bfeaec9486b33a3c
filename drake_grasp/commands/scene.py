"""Simulate a scenario, save each camera's images and a Meshcat recording, and report the cameras."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.multibody.tree import ModelInstanceIndex

from drake_grasp.campaigns.report import markdown_table
from drake_grasp.errors import UserError
from drake_grasp.io import atomic_write_text, depth_to_millimetres, write_png
from drake_grasp.scenarios.scenario import load_scenario, resolve_scenario_path
from drake_grasp.scenarios.station import Station, build_station
from drake_grasp.visualization.meshcat import new_meshcat


@dataclass
class SceneResult:
    station: Station
    cameras: dict[str, dict[str, Any]]
    models: list[str]
    sim_time_s: float
    sim_wall_s: float
    frames: list[Path]

    @property
    def realtime_factor(self) -> float:
        return self.sim_time_s / self.sim_wall_s if self.sim_wall_s > 0 else float("inf")


def model_names(station: Station) -> list[str]:
    plant = station.plant
    skip = {"WorldModelInstance", "DefaultModelInstance"}
    names = [plant.GetModelInstanceName(ModelInstanceIndex(i)) for i in range(plant.num_model_instances())]
    return [n for n in names if n not in skip]


def save_camera_frames(station: Station, context, frames_dir: Path, prefix: str = "") -> list[Path]:
    """``<camera>_color.png`` (8-bit RGB), ``<camera>_depth.png`` (16-bit mm, 0 = no return),
    ``<camera>_label.png`` (16-bit render labels) for every camera of the station."""
    written = []
    for name, config in station.cameras.items():
        stem = frames_dir / f"{prefix}{name}"
        if config.rgb:
            rgb = station.diagram.GetOutputPort(f"{name}.rgb_image").Eval(context).data
            written.append(write_png(Path(f"{stem}_color.png"), rgb))
        if config.depth:
            depth = station.diagram.GetOutputPort(f"{name}.depth_image").Eval(context).data
            written.append(write_png(Path(f"{stem}_depth.png"), depth_to_millimetres(depth)))
        if config.label:
            label = station.diagram.GetOutputPort(f"{name}.label_image").Eval(context).data
            written.append(write_png(Path(f"{stem}_label.png"), np.clip(label.squeeze(), 0, 65535).astype(np.uint16)))
    return written


def camera_report(station: Station, context) -> dict[str, dict[str, Any]]:
    out = {}
    for name in station.cameras:
        model = station.camera_model(name, context)
        out[name] = {k: v for k, v in model.to_dict().items() if k != "skew"}
    return out


def run_scene(scenario: str | Path, *, frames_dir: Path, recording: Path, duration: float = 0.5,
              frame_prefix: str = "", meshcat: Meshcat | None = None) -> SceneResult:
    """Load ``scenario``, simulate ``duration`` seconds while recording for Meshcat; write the last
    camera images to ``frames_dir`` and the recording (standalone HTML) to ``recording``."""
    if not duration > 0:
        raise UserError(f"--duration must be positive (got {duration})")
    path = resolve_scenario_path(scenario)
    station = build_station(load_scenario(path), meshcat=meshcat or new_meshcat(), source=str(path))
    simulator, context = station.simulator()
    station.visualizer.StartRecording()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - start
    station.visualizer.StopRecording()
    station.visualizer.PublishRecording()
    atomic_write_text(recording, station.meshcat.StaticHtml())
    frames = save_camera_frames(station, context, frames_dir, frame_prefix)
    return SceneResult(station, camera_report(station, context), model_names(station), duration, wall, frames)


def scene_report(scenario: str | Path, duration: float, result: SceneResult) -> tuple[dict[str, Any], str]:
    """``scene``'s report: its fields (the cameras' intrinsics and poses, the models) and markdown body."""
    fields = {"scenario": str(scenario), "duration_s": duration, "cameras": result.cameras,
              "models": result.models, "realtime_factor": round(result.realtime_factor, 3)}
    rows = [[n, c["width"], c["height"], round(c["fx"], 2), round(c["fy"], 2), c["cx"], c["cy"]]
            for n, c in result.cameras.items()]
    body = (f"Scenario `{scenario}` simulated for {duration} s "
            f"(real-time factor {result.realtime_factor:.2f}, Meshcat recording on).\n\n"
            f"Models: {', '.join(result.models)}\n\n"
            + markdown_table(["camera", "width", "height", "fx", "fy", "cx", "cy"], rows)
            + "\nFrames in `frames/`, recording in `recording.html`.\n")
    return fields, body
