"""``drake-grasp calibrate SCENARIO --camera NAME``: Zhang calibration of a station's camera from rendered views.

The table is cleared (the scenario's free objects left out) and an experimenter holds a printed checkerboard
(a generated texture on a thin board) in front of the camera at ``views`` random poses, 0.4-0.8 m away, tilted
15-50 deg, the whole board in view; each frame goes through the colour sensor model of realistic sensing
(:func:`drake_grasp.perception.sensing.camera_colour`). OpenCV finds the corners and fits the intrinsics;
then a larger board lies flat on the support (``--board-frame``, by default the table's or bench's top) where
the camera looks and at up to eight spots about it, each at a pose the experimenter measured; ``solvePnP`` gives
the camera pose from each, and their mean is the extrinsics. The simulator's
camera is read only to hold the board in view and to score the result against the truth.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import AddModel, ModelDirective

from drake_grasp.assets.objects import write_planar_object
from drake_grasp.campaigns.report import markdown_table
from drake_grasp.catalogue import COVER_LIFT
from drake_grasp.errors import UserError
from drake_grasp.io import atomic_write_text, write_png
from drake_grasp.perception.calibration import (
    Checkerboard,
    board_pose_in_camera,
    calibrate_intrinsics,
    calibrated_camera,
    find_corners,
    mean_pose,
)
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.drawing import draw_text
from drake_grasp.perception.sensing import EXPOSURE_RANGE, camera_colour
from drake_grasp.poses import pose_error
from drake_grasp.progress import progress
from drake_grasp.scenarios.scenario import Scenario, load_scenario, resolve_scenario_path
from drake_grasp.scenarios.station import Station, build_station

BOARD = "calibration_board"  # the board held up for the intrinsics
FLOOR_BOARD = "extrinsics_board"  # a larger one lying on the support: a far, oblique view wants big squares
BOARD_THICKNESS = 0.003  # m
SUPPORTS = ("table::top", "bench::top")  # where the extrinsics board lies by default, else the world's z = 0
DISTANCE = (0.4, 0.8)  # m from the camera, along its axis
TILT = (np.radians(15.0), np.radians(50.0))  # the board's tilt from facing the camera: foreshortening fixes the focal length
MAX_ROLL = np.radians(30.0)
EDGE_PX = 10  # the whole board stays this far inside the image


def _cleared(scenario: Scenario) -> Scenario:
    """The scenario without its free objects (a cleared table): only welded models and robots stay."""
    welded = {d.add_weld.child.split("::")[0] for d in scenario.directives if d.add_weld is not None}
    robots = {r.model for r in scenario.robots.values()}
    scenario.directives = [d for d in scenario.directives
                           if d.add_model is None or d.add_model.name in welded | robots]
    scenario.holds = []
    return scenario


def _in_view(camera: CameraModel, X_WB: RigidTransform, board: Checkerboard) -> bool:
    uv, z = camera.project((X_WB.multiply(board.outline_B(COVER_LIFT).T)).T)
    return bool(np.all(z > 0) and np.all(uv >= EDGE_PX) and np.all(uv[:, 0] <= camera.width - EDGE_PX)
                and np.all(uv[:, 1] <= camera.height - EDGE_PX))


def _held_pose(rng: np.random.Generator, camera: CameraModel, board: Checkerboard) -> RigidTransform:
    """A pose at which a person holds the board in view, facing the camera (its image's top up)."""
    for _ in range(200):
        d = rng.uniform(*DISTANCE)
        p_CB = np.array([rng.uniform(-0.3, 0.3) * d, rng.uniform(-0.2, 0.2) * d, d])
        axis = rng.uniform(0, 2 * np.pi)
        tilt = RotationMatrix.MakeFromOneVector([np.cos(axis), np.sin(axis), 0.0], 0) @ RotationMatrix.MakeXRotation(
            rng.uniform(*TILT)) @ RotationMatrix.MakeFromOneVector([np.cos(axis), np.sin(axis), 0.0], 0).inverse()
        R_CB = RotationMatrix.MakeXRotation(np.pi) @ tilt @ RotationMatrix.MakeZRotation(rng.uniform(-MAX_ROLL,
                                                                                                    MAX_ROLL))
        X_WB = camera.X_WC @ RigidTransform(R_CB, p_CB)
        if _in_view(camera, X_WB, board):
            return X_WB
    raise UserError("calibrate: no board pose fits in the camera's view (is the camera's field of view tiny?)")


def _lying_poses(station: Station, context, camera: CameraModel, board: Checkerboard, frame: str | None
                 ) -> list[RigidTransform]:
    """Where the board may lie flat on the support, the first where the camera looks, the others shifted
    about it (a robot may hide the first): the board's top edge towards the image's top, wholly in view."""
    plant = station.plant
    names = [frame] if frame else list(SUPPORTS)
    X_WS = RigidTransform()
    for name in names:
        model, _, local = name.rpartition("::")
        if model and plant.HasModelInstanceNamed(model) and plant.HasFrameNamed(
                local, plant.GetModelInstanceByName(model)):
            X_WS = plant.GetFrameByName(local, plant.GetModelInstanceByName(model)).CalcPoseInWorld(
                station.plant_context(context))
            break
    else:
        if frame:
            raise UserError(f"calibrate: '--board-frame': no frame '{frame}' in the scenario (write it as model::frame)")
    axis = camera.X_WC.rotation().col(2)
    origin = camera.X_WC.translation()
    height = X_WS.translation()[2] + BOARD_THICKNESS
    if axis[2] >= -1e-6:
        raise UserError("calibrate: the camera does not look down at the support; the board cannot lie in view")
    centre = origin + (height - origin[2]) / axis[2] * axis
    up = -camera.X_WC.rotation().col(1)  # the image's top, in the world
    yaw = float(np.arctan2(up[1], up[0]))  # the board's +y (its printed top) that way
    poses = [RigidTransform(RollPitchYaw(0.0, 0.0, yaw - np.pi / 2), centre + [dx, dy, 0.0])
             for dx, dy in [(0.0, 0.0), *[(0.1 * np.cos(a), 0.1 * np.sin(a)) for a in np.linspace(0, 2 * np.pi, 8,
                                                                                                 endpoint=False)]]]
    return [X for X in poses if _in_view(camera, X, board)]


def run_calibration(scenario: str | Path, camera_name: str, out: Path, *, views: int = 30, seed: int = 0,
                    board_frame: str | None = None) -> tuple[dict[str, Any], str]:
    """Calibrate ``camera_name`` of ``scenario``; writes ``out/camera.yaml`` and views; returns report fields."""
    if views < 3:
        raise UserError(f"--views must be at least 3 (15 or more for a good fit; got {views})")
    path = resolve_scenario_path(scenario)
    base = load_scenario(path)
    if camera_name not in base.cameras:
        raise UserError(f"{path}: no camera '{camera_name}' (cameras: {', '.join(base.cameras) or 'none'})")
    board, lying_board = Checkerboard(), Checkerboard(square=0.045)
    folder = out / "board"
    folder.mkdir(parents=True, exist_ok=True)
    scenario_ = _cleared(base)
    for name, printed in ((BOARD, board), (FLOOR_BOARD, lying_board)):
        texture = write_png(folder / f"{name}_print.png", printed.image())
        sdf = write_planar_object(folder, name, texture, *printed.size, thickness=BOARD_THICKNESS)
        scenario_.directives.append(ModelDirective(add_model=AddModel(name=name, file=f"file://{sdf.resolve()}")))
    for name, config in scenario_.cameras.items():
        config.depth = config.label = False
        config.rgb = name == camera_name
    station = build_station(scenario_, source=str(path))
    context = station.diagram.CreateDefaultContext()
    plant, plant_context = station.plant, station.plant_context(context)
    bodies = {name: plant.GetBodyByName("body", plant.GetModelInstanceByName(name)) for name in (BOARD, FLOOR_BOARD)}
    truth = station.camera_model(camera_name, context)
    rng = np.random.default_rng(seed)
    exposure = rng.uniform(*EXPOSURE_RANGE)
    away = RigidTransform([0.0, 0.0, -50.0])  # the board not in use, out of sight

    def look(X_WB: RigidTransform, name: str = BOARD) -> tuple[np.ndarray, np.ndarray | None]:
        for other, body in bodies.items():
            plant.SetFreeBodyPose(plant_context, body, X_WB if other == name else away)
        rgb = camera_colour(station.render(camera_name, context, ("rgb",))["rgb"], rng, exposure)
        return rgb, find_corners(rgb, board if name == BOARD else lying_board)

    found, missed = [], 0
    bar = progress(None, total=views, desc="board views", unit="view")
    while len(found) < views and missed < 3 * views:
        rgb, corners = look(_held_pose(rng, truth, board))
        if corners is None:
            missed += 1
            continue
        found.append(corners)
        bar.update(1)
        if len(found) <= 4:
            write_png(out / "views" / f"view{len(found) - 1}.png", _annotate(rgb, corners))
    bar.close()
    if len(found) < 3:
        raise UserError(f"calibrate: the board was found in only {len(found)} of {len(found) + missed} views")
    intrinsics = calibrate_intrinsics(found, board, (truth.width, truth.height))
    # The larger board where it fits the view (else the held one laid down), at each measured spot it is seen
    # whole from; the camera poses the spots give are averaged.
    estimates = []
    for name, printed in ((FLOOR_BOARD, lying_board), (BOARD, board)):
        for X_WB in _lying_poses(station, context, truth, printed, board_frame):
            rgb, corners = look(X_WB, name)
            if corners is None:
                continue
            if not estimates:
                write_png(out / "views" / "extrinsics.png", _annotate(rgb, corners))
            X_CB = board_pose_in_camera(corners, printed, intrinsics, lift=COVER_LIFT)
            estimates.append(X_WB @ X_CB.inverse())
        if estimates:
            break
    if not estimates:
        raise UserError("calibrate: no board lying on the support is seen whole by the camera")
    camera = calibrated_camera(intrinsics, truth.width, truth.height, mean_pose(estimates), RigidTransform())
    atomic_write_text(out / "camera.yaml", "# drake-grasp calibrate: Zhang's method (the fitted distortion is in "
                      "report.json; the renderer's camera has none)\n" + yaml.safe_dump(camera.to_dict(),
                                                                                         sort_keys=False))
    translation, rotation = pose_error(camera.X_WC, truth.X_WC)
    fields = {
        "scenario": str(scenario), "camera": camera_name, "views": intrinsics.views, "views_missed": missed,
        "views_dropped": len(found) - intrinsics.views, "extrinsics_views": len(estimates),
        "intrinsics": {"fx": intrinsics.fx, "fy": intrinsics.fy, "cx": intrinsics.cx, "cy": intrinsics.cy,
                       "skew": intrinsics.skew},
        "distortion": intrinsics.distortion,
        "truth": {"fx": truth.fx, "fy": truth.fy, "cx": truth.cx, "cy": truth.cy, "skew": truth.skew},
        "focal_error_pct": round(100.0 * max(abs(intrinsics.fx / truth.fx - 1), abs(intrinsics.fy / truth.fy - 1)), 4),
        "principal_point_error_px": round(float(np.hypot(intrinsics.cx - truth.cx, intrinsics.cy - truth.cy)), 4),
        "reprojection_rms_px": round(intrinsics.reprojection_rms_px, 4),
        "extrinsics_error": {"translation_mm": round(translation * 1000.0, 3),
                             "rotation_deg": round(float(np.degrees(rotation)), 4)},
        "camera_file": str(out / "camera.yaml"),
    }
    rows = [[k, round(fields["intrinsics"][k], 3), round(fields["truth"][k], 3)] for k in ("fx", "fy", "cx", "cy")]
    body_md = (f"Camera `{camera_name}` of `{scenario}` calibrated from {len(found)} board views "
               f"({missed} missed), Zhang's method (OpenCV).\n\n"
               + markdown_table(["", "calibrated", "truth"], rows)
               + f"\nFocal error {fields['focal_error_pct']} %, principal point {fields['principal_point_error_px']} px"
                 f" off, reprojection RMS {fields['reprojection_rms_px']} px; extrinsics from the board on the support: "
                 f"{fields['extrinsics_error']['translation_mm']} mm, {fields['extrinsics_error']['rotation_deg']} deg "
                 f"from the truth.\n\nCamera file: `camera.yaml` (`drake-grasp perceive --camera`); views: `views/`.\n")
    return fields, body_md


def _annotate(rgb: np.ndarray, corners: np.ndarray) -> np.ndarray:
    import cv2

    image = np.ascontiguousarray(rgb[:, :, :3]).copy()
    for k, (u, v) in enumerate(corners):
        cv2.circle(image, (int(round(u)), int(round(v))), 3, (255, 40, 40) if k == 0 else (40, 220, 40), -1)
    return draw_text(image, f"{len(corners)} corners")
