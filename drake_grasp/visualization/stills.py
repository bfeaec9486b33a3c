"""A still of each pipeline's robot in its scenario, rendered by an ``RgbdSensor`` added to the scenario for
the picture: a camera a few metres off that sees the whole robot at its default posture, with what it works
on (the tripod and wrench, the table and its parts, the bench)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.sensors import CameraConfig

from drake_grasp.io import write_png
from drake_grasp.perception.drawing import draw_text
from drake_grasp.scenarios.scenario import load_scenario
from drake_grasp.scenarios.station import build_station

STILL = "still"  # the camera added for the picture
# Per scenario: the camera's eye p_WE and the point p_WT it looks at (world frame, m), and the caption.
VIEWS: dict[str, tuple[tuple[float, float, float], tuple[float, float, float], str]] = {
    "pr2_tripod": ((2.4, -2.0, 1.7), (0.4, 0.0, 0.8), "trained-grasp: PR2-like humanoid, tripod"),
    "lwa4d_table": ((1.4, -1.3, 1.5), (0.0, 0.0, 0.95), "pose-class: LWA 4D-like arm, table"),
    "arm5_bench": ((0.55, -0.6, 1.15), (-0.05, 0.0, 0.82), "grasp-rectangle: 5-DOF arm, bench"),
}


def looking_at(p_WE: np.ndarray, p_WT: np.ndarray) -> RigidTransform:
    """The pose X_WC of a camera (optical frame: z forward, x right, y down) at ``p_WE`` looking at ``p_WT``,
    upright (its x axis level)."""
    z = np.asarray(p_WT, float) - p_WE
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return RigidTransform(RotationMatrix(np.column_stack([x, np.cross(z, x), z])), p_WE)


def robot_still(scenario_name: str, p_WE: tuple[float, float, float], p_WT: tuple[float, float, float], *,
                width: int = 640, height: int = 480) -> np.ndarray:
    """Scenario ``scenario_name`` at its default posture, seen from ``p_WE`` towards ``p_WT``: an RGB image."""
    scenario = load_scenario(scenario_name)
    scenario.sensing = "ideal"
    camera = CameraConfig(width=width, height=height, rgb=True, depth=False, label=False, z_near=0.1, z_far=10.0)
    camera.focal = CameraConfig.FovDegrees(y=40.0)
    camera.X_PB = Transform(looking_at(np.asarray(p_WE, float), np.asarray(p_WT, float)))
    scenario.cameras = {**scenario.cameras, STILL: camera}
    station = build_station(scenario, source=f"{scenario_name} (still)")
    context = station.diagram.CreateDefaultContext()
    station.initialize(context)
    return station.render(STILL, context, ("rgb",))["rgb"][:, :, :3]


def robot_stills(path: Path) -> Path:
    """Each pipeline's robot (:data:`VIEWS`) side by side, captioned, as a PNG at ``path``."""
    images = [draw_text(robot_still(name, eye, target).copy(), caption) for name, (eye, target, caption)
              in VIEWS.items()]
    return write_png(path, np.hstack(images))
