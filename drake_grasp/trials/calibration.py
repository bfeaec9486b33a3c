"""``drake-grasp calibrate SCENARIO --camera NAME``: Zhang calibration of a station's camera from rendered views.

The table is cleared (the scenario's free objects left out) and an experimenter holds a printed checkerboard
(a generated texture on a thin board) in front of the camera at ``views`` random poses, 0.4-0.8 m away, tilted
15-50 deg, the whole board in view; each frame goes through the colour sensor model of realistic sensing
(:func:`drake_grasp.perception.sensing.camera_colour`). OpenCV finds the corners and fits the intrinsics.

The extrinsics, where the scenario has a robot, come from the robot itself (``hand-eye``): it holds a smaller
board in its gripper and shows it to the camera at poses its arm reaches; its encoders (each off by a fixed
offset, as realistic sensing's) give the gripper's poses, PnP the board's, and
:func:`~drake_grasp.perception.calibration.solve_hand_eye` the camera in the frame it is mounted on (the world,
or the PR2's head) and the board in the gripper, neither known before. Then the larger board, laid on the
support (``--board-frame``, by default the table's or bench's top) at marks whose positions on it a ruler
gives, measures the support's pose through the calibrated camera (``table.json``). Without a robot (``board``)
the board lying on the support at measured poses gives the extrinsics instead (``solvePnP``, the mean of up to
nine spots). The simulator's camera is read only to hold the boards in view and to score the result against
the truth.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import AddModel, ModelDirective
from pydrake.multibody.tree import Body

from drake_grasp.assets.objects import write_planar_object
from drake_grasp.campaigns.report import markdown_table
from drake_grasp.catalogue import COVER_LIFT
from drake_grasp.errors import UserError
from drake_grasp.io import atomic_write_text, write_png
from drake_grasp.perception.calibration import (
    ENCODERS_FILE,
    SUPPORT_FILE,
    Checkerboard,
    HandEye,
    Intrinsics,
    board_pose_in_camera,
    calibrate_intrinsics,
    calibrated_camera,
    find_corners,
    mean_pose,
    solve_hand_eye,
)
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.drawing import draw_text
from drake_grasp.perception.sensing import (
    ENCODER_SIGMA,
    EXPOSURE_RANGE,
    camera_colour,
    encoder_reading,
    has_encoder,
    joint_chain,
)
from drake_grasp.planning.ik import IkOptions, solve_arm_ik
from drake_grasp.planning.scene import PlanningScene
from drake_grasp.poses import pose_error
from drake_grasp.progress import progress
from drake_grasp.scenarios.scenario import Scenario, load_scenario, resolve_scenario_path
from drake_grasp.scenarios.station import Station, build_station

BOARD = "calibration_board"  # the board held up for the intrinsics
FLOOR_BOARD = "extrinsics_board"  # a larger one lying on the support: a far, oblique view wants big squares
HAND_BOARD = "hand_board"  # a smaller one the robot holds
BOARD_THICKNESS = 0.003  # m
SUPPORTS = ("table::top", "bench::top")  # where the extrinsics board lies by default, else the world's z = 0
EXTRINSICS = ("hand-eye", "board")
DISTANCE = (0.4, 0.8)  # m from the camera, along its axis
HAND_DISTANCE = (0.45, 0.85)  # m: where the robot shows its board
TILT = (np.radians(15.0), np.radians(50.0))  # the board's tilt from facing the camera: foreshortening fixes the focal length
MAX_ROLL = np.radians(30.0)
EDGE_PX = 10  # the whole board stays this far inside the image
MOUNT_TURN = np.radians(15.0)  # rad: how far each joint carrying the camera turns between views
MARK_SIGMA = 0.001  # m per axis: a mark's position on the support as a ruler gives it
MARK_YAW_SIGMA = np.radians(0.2)  # rad: the board's turn on its mark
Look = Callable[[RigidTransform], tuple[np.ndarray, "np.ndarray | None"]]  # a view of a board at X_WB, its corners


def _cleared(scenario: Scenario) -> Scenario:
    """The scenario without its free objects (a cleared table): only welded models and robots stay, the robots'
    readings raw (their encoders' calibration is what a hand-eye calibration measures)."""
    welded = {d.add_weld.child.split("::")[0] for d in scenario.directives if d.add_weld is not None}
    robots = {r.model for r in scenario.robots.values()}
    for driver in scenario.robots.values():
        driver.encoder_calibration = {}
    scenario.directives = [d for d in scenario.directives
                           if d.add_model is None or d.add_model.name in welded | robots]
    scenario.holds = []
    return scenario


def _in_view(camera: CameraModel, X_WB: RigidTransform, board: Checkerboard) -> bool:
    uv, z = camera.project((X_WB.multiply(board.outline_B(COVER_LIFT).T)).T)
    return bool(np.all(z > 0) and np.all(uv >= EDGE_PX) and np.all(uv[:, 0] <= camera.width - EDGE_PX)
                and np.all(uv[:, 1] <= camera.height - EDGE_PX))


def _held_pose(rng: np.random.Generator, camera: CameraModel, board: Checkerboard,
               distance: tuple[float, float] = DISTANCE, flip: bool = False) -> RigidTransform:
    """A pose at which the board is held in view, facing the camera (its image's top up; down if ``flip``)."""
    for _ in range(200):
        d = rng.uniform(*distance)
        p_CB = np.array([rng.uniform(-0.3, 0.3) * d, rng.uniform(-0.2, 0.2) * d, d])
        axis = rng.uniform(0, 2 * np.pi)
        tilt = RotationMatrix.MakeFromOneVector([np.cos(axis), np.sin(axis), 0.0], 0) @ RotationMatrix.MakeXRotation(
            rng.uniform(*TILT)) @ RotationMatrix.MakeFromOneVector([np.cos(axis), np.sin(axis), 0.0], 0).inverse()
        roll = rng.uniform(-MAX_ROLL, MAX_ROLL) + (np.pi if flip else 0.0)
        R_CB = RotationMatrix.MakeXRotation(np.pi) @ tilt @ RotationMatrix.MakeZRotation(roll)
        X_WB = camera.X_WC @ RigidTransform(R_CB, p_CB)
        if _in_view(camera, X_WB, board):
            return X_WB
    raise UserError("calibrate: no board pose fits in the camera's view (is the camera's field of view tiny?)")


def _support_pose(station: Station, context, frame: str | None, required: bool = True
                  ) -> tuple[RigidTransform, str] | None:
    """Where the board is laid: the support's frame (``frame``, else the first of SUPPORTS in the scenario,
    else the world's z = 0, "world") in the world, for the simulation and the score (None when there is none
    and not ``required``)."""
    plant = station.plant
    for name in [frame] if frame else list(SUPPORTS):
        model, _, local = name.rpartition("::")
        if model and plant.HasModelInstanceNamed(model) and plant.HasFrameNamed(
                local, plant.GetModelInstanceByName(model)):
            return plant.GetFrameByName(local, plant.GetModelInstanceByName(model)).CalcPoseInWorld(
                station.plant_context(context)), name
    if frame:
        raise UserError(f"calibrate: '--board-frame': no frame '{frame}' in the scenario (write it as model::frame)")
    return (RigidTransform(), "world") if required else None


def _lying_poses(X_WS: RigidTransform, camera: CameraModel, board: Checkerboard) -> list[RigidTransform]:
    """Where the board may lie flat on the support at X_WS, the first where the camera looks, the others
    shifted about it (a robot may hide the first): the board's top edge towards the image's top, wholly in view."""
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


def _robot_arms(station: Station, arm: str | None) -> tuple[str, list[str]]:
    """The robot and arms that present the board in turn: the first robot's ``arm`` (default: every arm)."""
    robot = next(iter(station.scenario.robots))
    arms = station.scenario.robots[robot].arms
    if arm is not None and arm not in arms:
        raise UserError(f"calibrate: '--arm': robot '{robot}' has no arm '{arm}' (arms: {', '.join(arms)})")
    return robot, [arm] if arm is not None else list(arms)


def _mount(station: Station, camera_name: str) -> Body | None:
    """The body the camera hangs from when joints move it (the PR2's head), else None (fixed in the world)."""
    body = station.camera_body(camera_name)
    return body if any(j.num_positions() > 0 for j in joint_chain(station.plant, body)) else None


def _hand_eye(station: Station, context, camera_name: str, truth: CameraModel, board: Checkerboard,
              intrinsics: Intrinsics, rng: np.random.Generator, *, views: int, arm: str | None, look: Look,
              out: Path) -> tuple[HandEye, dict[str, Any]]:
    """The robot holds ``board`` in a gripper and shows it to the camera at ``views`` poses an arm reaches, with
    each of its arms in turn (``arm`` alone where given): Drake IK to a pose facing the camera; a camera on a
    head turns it too, up to MOUNT_TURN a joint. Its encoders are each off by a fixed offset (the robot's own
    where the station models its encoders, else drawn with realistic sensing's ENCODER_SIGMA);
    :func:`solve_hand_eye` fits the camera in its mount frame (the world for a fixed camera), the board in each
    gripper and the offsets of the joints between them: the robot's kinematic calibration, its readings' offsets
    (``encoder_calibration``, by joint name) for its driver to take off."""
    plant, plant_context = station.plant, station.plant_context(context)
    robot, arms = _robot_arms(station, arm)
    planning = PlanningScene(station)
    mount = _mount(station, camera_name)
    mount_joints = [] if mount is None else [j for j in joint_chain(plant, mount) if j.num_positions() == 1]
    arm_joints = {name: [j for j in joint_chain(plant, planning.arm(robot, name).G.body()) if j.num_positions() == 1]
                  for name in arms}
    # The joints whose offsets the views tell apart: those between the camera and a gripper (the torso, in
    # both chains, cancels).
    fitted = [j for name in arms for j in arm_joints[name] if j not in mount_joints and has_encoder(j)]
    fitted += [j for j in mount_joints if not any(j in chain for chain in arm_joints.values()) and has_encoder(j)]
    every = [plant.get_joint(i) for i in plant.GetJointIndices()]
    offsets = {j.position_start(): ENCODER_SIGMA[j.type_name()] * rng.standard_normal()
               for j in every if has_encoder(j)}
    # A robot whose encoders its scenario models reads off by its own offsets (the ones its trials read).
    offsets |= station.encoder_offsets
    height = board.size[1]
    # The board clamped by its edge between the fingers (they close along y_G): its face along y_G, its printed
    # top away from the palm along x_G. Unknown to the fit.
    X_GB = RigidTransform(RotationMatrix(np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])),
                          [height / 2 - 0.01, 0.0, 0.0])
    q_home = plant.GetPositions(plant_context).copy()
    measuring = plant.CreateDefaultContext()

    def frames(q_read: np.ndarray, grip: int) -> tuple[RigidTransform, RigidTransform]:
        """X_WR and X_RG of arm ``arms[grip]`` with the plant at ``q_read``."""
        plant.SetPositions(measuring, q_read)
        X_WR = RigidTransform() if mount is None else mount.EvalPoseInWorld(measuring)
        return X_WR, X_WR.inverse() @ planning.arm(robot, arms[grip]).G.CalcPoseInWorld(measuring)

    readings, found, grips, tried = [], [], [], 0
    bar = progress(None, total=views * len(arms), desc="hand-eye views", unit="view")
    for grip, name in enumerate(arms):
        scene = planning.arm(robot, name)
        shown, tries = 0, 0
        while shown < views and tries < 6 * views:
            tries += 1
            q = q_home.copy()
            for joint in mount_joints:
                if joint.type_name() == "revolute":
                    q[joint.position_start()] += rng.uniform(-MOUNT_TURN, MOUNT_TURN)
            plant.SetPositions(plant_context, q)
            camera = station.camera_model(camera_name, context)  # where the turned head looks
            X_WB_wanted = _held_pose(rng, camera, board, HAND_DISTANCE, flip=bool(rng.integers(2)))
            result = solve_arm_ik(planning, q, (robot, name), X_WB_wanted @ X_GB.inverse(),
                                  IkOptions(position_tolerance=0.02, orientation_tolerance=np.radians(8.0), restarts=3,
                                            seed=int(rng.integers(2 ** 31))))
            if not result.success:
                continue
            q[scene.posture_indices] = result.q
            plant.SetPositions(plant_context, q)
            X_WB = scene.G.CalcPoseInWorld(plant_context) @ X_GB
            if not _in_view(camera, X_WB, board):
                continue
            rgb, corners = look(X_WB)
            if corners is None:
                continue
            readings.append(encoder_reading(q, offsets))
            found.append(corners)
            grips.append(grip)
            shown += 1
            bar.update(1)
            if shown <= 2:
                write_png(out / "views" / f"hand_eye{len(found) - 1}.png", _annotate(rgb, corners))
        tried += tries
        if shown < 3:
            raise UserError(f"calibrate: the {robot}'s {name} arm showed the board whole in only {shown} of {tries} "
                            "poses (is the camera facing the arm's reach? '--extrinsics board' takes them from a "
                            "board lying on the support instead)")
    bar.close()
    plant.SetPositions(plant_context, q_home)

    def corrected(q_read: np.ndarray, correction: np.ndarray) -> np.ndarray:
        """The reading ``q_read`` less ``correction`` on the fitted joints."""
        return encoder_reading(q_read, {j.position_start(): -dq for j, dq in zip(fitted, correction)})

    def kinematics(correction: np.ndarray) -> list[RigidTransform]:
        return [frames(corrected(q_read, correction), grip)[1] for q_read, grip in zip(readings, grips)]

    fit = solve_hand_eye(kinematics, found, board, intrinsics, grips=grips, lift=COVER_LIFT,
                         offset_sigma=np.array([ENCODER_SIGMA[j.type_name()] for j in fitted]))
    X_WR_read, _ = frames(corrected(encoder_reading(q_home, offsets), fit.offsets), 0)
    X_WR_true = RigidTransform() if mount is None else mount.EvalPoseInWorld(plant_context)
    translation, rotation = pose_error(fit.X_RC, X_WR_true.inverse() @ truth.X_WC)
    true_offsets = np.array([offsets[j.position_start()] for j in fitted])
    return fit, {"method": "hand-eye", "robot": robot, "arms": arms, "views": fit.views,
                 "views_dropped": fit.views_dropped, "poses_tried": tried,
                 "reprojection_rms_px": round(fit.reprojection_rms_px, 4),
                 "mount_frame": "world" if mount is None else mount.scoped_name().to_string(),
                 "offsets_fitted": [j.name() for j in fitted],
                 "encoder_calibration": {j.name(): float(dq) for j, dq in zip(fitted, fit.offsets)},
                 "offset_error_deg_max": round(float(np.degrees(np.max(np.abs(fit.offsets - true_offsets)))), 4)
                 if len(fitted) else None,
                 "X_WC": X_WR_read @ fit.X_RC,
                 "error": {"translation_mm": round(translation * 1000.0, 3),
                           "rotation_deg": round(float(np.degrees(rotation)), 4)}}


def _support(station: Station, context, truth: CameraModel, board: Checkerboard, intrinsics: Intrinsics, *,
             frame: str | None, look: Look, out: Path) -> tuple[list[RigidTransform], list[RigidTransform], str]:
    """The board lying on the support at its marks: (each mark's X_WB, the camera's view of the board there
    X_CB), and the support's frame name."""
    marks, seen = [], []
    X_WS, name = _support_pose(station, context, frame)
    for X_WB in _lying_poses(X_WS, truth, board):
        rgb, corners = look(X_WB)
        if corners is None:
            continue
        if not seen:
            write_png(out / "views" / "support.png", _annotate(rgb, corners))
        marks.append(X_WB)
        seen.append(board_pose_in_camera(corners, board, intrinsics, lift=COVER_LIFT))
    return marks, seen, name


def run_calibration(scenario: str | Path, camera_name: str, out: Path, *, views: int = 30, seed: int = 0,
                    board_frame: str | None = None, extrinsics: str | None = None, arm: str | None = None,
                    hand_views: int = 25) -> tuple[dict[str, Any], str]:
    """Calibrate ``camera_name`` of ``scenario``; writes ``out/camera.yaml`` and views; returns report fields.

    ``extrinsics``: ``"hand-eye"`` (the scenario's robot shows the board; its default when it has one) or
    ``"board"`` (a board lying on the support at a measured pose). After a hand-eye calibration the board laid
    on the support (where there is one) measures it: ``out/table.json`` holds the support's pose as the
    calibrated camera sees it."""
    if views < 3:
        raise UserError(f"--views must be at least 3 (15 or more for a good fit; got {views})")
    path = resolve_scenario_path(scenario)
    base = load_scenario(path)
    if camera_name not in base.cameras:
        raise UserError(f"{path}: no camera '{camera_name}' (cameras: {', '.join(base.cameras) or 'none'})")
    extrinsics = extrinsics or ("hand-eye" if base.robots else "board")
    if extrinsics not in EXTRINSICS:
        raise UserError(f"calibrate: '--extrinsics' must be one of {', '.join(EXTRINSICS)} (got '{extrinsics}')")
    if extrinsics == "hand-eye" and not base.robots:
        raise UserError(f"{path}: '--extrinsics hand-eye' needs a robot in the scenario to hold the board")
    board, lying_board, hand_board = Checkerboard(), Checkerboard(square=0.045), Checkerboard(square=0.025)
    folder = out / "board"
    folder.mkdir(parents=True, exist_ok=True)
    scenario_ = _cleared(base)
    printed_boards = {BOARD: board, FLOOR_BOARD: lying_board, HAND_BOARD: hand_board}
    for name, printed in printed_boards.items():
        texture = write_png(folder / f"{name}_print.png", printed.image())
        sdf = write_planar_object(folder, name, texture, *printed.size, thickness=BOARD_THICKNESS)
        scenario_.directives.append(ModelDirective(add_model=AddModel(name=name, file=f"file://{sdf.resolve()}")))
    for name, config in scenario_.cameras.items():
        config.depth = config.label = False
        config.rgb = name == camera_name
    station = build_station(scenario_, source=str(path))
    context = station.diagram.CreateDefaultContext()
    plant, plant_context = station.plant, station.plant_context(context)
    bodies = {name: plant.GetBodyByName("body", plant.GetModelInstanceByName(name)) for name in printed_boards}
    truth = station.camera_model(camera_name, context)
    rng = np.random.default_rng(seed)
    exposure = rng.uniform(*EXPOSURE_RANGE)
    away = RigidTransform([0.0, 0.0, -50.0])  # the board not in use, out of sight

    def looker(name: str) -> Look:
        """A view of board ``name`` at X_WB (the others out of sight) and its corners found."""
        def look(X_WB: RigidTransform) -> tuple[np.ndarray, np.ndarray | None]:
            for other, body in bodies.items():
                plant.SetFreeBodyPose(plant_context, body, X_WB if other == name else away)
            rgb = camera_colour(station.render(camera_name, context, ("rgb",))["rgb"], rng, exposure)
            return rgb, find_corners(rgb, printed_boards[name])
        return look

    look = looker(BOARD)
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
    fields: dict[str, Any] = {
        "scenario": str(scenario), "camera": camera_name, "views": intrinsics.views, "views_missed": missed,
        "views_dropped": len(found) - intrinsics.views,
        "intrinsics": {"fx": intrinsics.fx, "fy": intrinsics.fy, "cx": intrinsics.cx, "cy": intrinsics.cy,
                       "skew": intrinsics.skew},
        "distortion": intrinsics.distortion,
        "truth": {"fx": truth.fx, "fy": truth.fy, "cx": truth.cx, "cy": truth.cy, "skew": truth.skew},
        "focal_error_pct": round(100.0 * max(abs(intrinsics.fx / truth.fx - 1), abs(intrinsics.fy / truth.fy - 1)), 4),
        "principal_point_error_px": round(float(np.hypot(intrinsics.cx - truth.cx, intrinsics.cy - truth.cy)), 4),
        "reprojection_rms_px": round(intrinsics.reprojection_rms_px, 4),
    }
    mount_frame, X_MC = None, None
    if extrinsics == "hand-eye":
        fit, hand_eye = _hand_eye(station, context, camera_name, truth, hand_board, intrinsics, rng,
                                  views=hand_views, arm=arm, look=looker(HAND_BOARD), out=out)
        X_WC = hand_eye.pop("X_WC")
        fields["hand_eye"] = hand_eye
        if hand_eye["mount_frame"] != "world":
            mount_frame, X_MC = hand_eye["mount_frame"], fit.X_RC
        fields["extrinsics_error"] = hand_eye["error"]  # the camera in its mount frame (the head's, the world)
    else:
        # The larger board where it fits the view (else the held one laid down), at each spot it is seen whole
        # from, each at a pose the experimenter measured; the camera poses the spots give are averaged.
        estimates = []
        for name in (FLOOR_BOARD, BOARD):
            marks, seen, _ = _support(station, context, truth, printed_boards[name], intrinsics, frame=board_frame,
                                      look=looker(name), out=out)
            estimates = [X_WB @ X_CB.inverse() for X_WB, X_CB in zip(marks, seen)]
            if estimates:
                break
        if not estimates:
            raise UserError("calibrate: no board lying on the support is seen whole by the camera")
        X_WC = mean_pose(estimates)
        fields["extrinsics_views"] = len(estimates)
    camera = calibrated_camera(intrinsics, truth.width, truth.height, X_WC, RigidTransform(), mount_frame=mount_frame,
                               X_MC=X_MC)
    translation, rotation = pose_error(camera.X_WC, truth.X_WC)
    fields["extrinsics"] = extrinsics
    fields.setdefault("extrinsics_error", {"translation_mm": round(translation * 1000.0, 3),
                                           "rotation_deg": round(float(np.degrees(rotation)), 4)})
    fields["X_WC_error"] = {"translation_mm": round(translation * 1000.0, 3),
                            "rotation_deg": round(float(np.degrees(rotation)), 4)}
    atomic_write_text(out / "camera.yaml", "# drake-grasp calibrate: Zhang's method (the fitted distortion is in "
                      "report.json; the renderer's camera has none)\n" + yaml.safe_dump(camera.to_dict(),
                                                                                         sort_keys=False))
    fields["camera_file"] = str(out / "camera.yaml")
    if extrinsics == "hand-eye":
        atomic_write_text(out / ENCODERS_FILE, "# drake-grasp calibrate: the robot's encoder offsets the hand-eye fit "
                          "measured (rad, m), for its driver to take off its readings\n" + yaml.safe_dump(
                              {"robot": fields["hand_eye"]["robot"],
                               "encoder_calibration": fields["hand_eye"]["encoder_calibration"]}, sort_keys=False))
        fields["encoders_file"] = str(out / ENCODERS_FILE)
    support_md = ""
    if mount_frame is None and _support_pose(station, context, board_frame, required=False) is not None:
        marks, seen, support_name = _support(station, context, truth, lying_board, intrinsics, frame=board_frame,
                                             look=looker(FLOOR_BOARD), out=out)
        if seen:
            # Each mark's pose on the support (its coordinates as measured with a ruler) and the camera's view of
            # the board there give the support's pose; their mean is the measurement.
            X_WS_true, _ = _support_pose(station, context, board_frame)
            X_WS = mean_pose([camera.X_WC @ X_CB @ (_ruled(X_WS_true.inverse() @ X_WB, rng)).inverse()
                              for X_WB, X_CB in zip(marks, seen)])
            table = {"frame": support_name, "height_m": float(X_WS.translation()[2]),
                     "X_WT": X_WS.GetAsMatrix4().tolist(), "views": len(seen)}
            atomic_write_text(out / SUPPORT_FILE, json.dumps(table) + "\n")
            error_t, error_r = pose_error(X_WS, X_WS_true)
            fields["support"] = {"frame": support_name, "views": len(seen), "file": str(out / SUPPORT_FILE),
                                 "height_error_mm": round(1000.0 * (X_WS.translation()[2] - X_WS_true.translation()[2]), 3),
                                 "translation_error_mm": round(1000.0 * error_t, 3),
                                 "rotation_error_deg": round(float(np.degrees(error_r)), 4)}
            support_md = (f" The board laid on `{support_name}` at {len(seen)} marks measures it "
                          f"{fields['support']['height_error_mm']} mm high of the truth "
                          f"({fields['support']['translation_error_mm']} mm, {fields['support']['rotation_error_deg']}"
                          f" deg in all): `{SUPPORT_FILE}`.")
    rows = [[k, round(fields["intrinsics"][k], 3), round(fields["truth"][k], 3)] for k in ("fx", "fy", "cx", "cy")]
    how = ("hand-eye: the robot's arm showed the board held in its gripper at "
           f"{fields['hand_eye']['views']} poses, read by its encoders; the camera in `{fields['hand_eye']['mount_frame']}`"
           if extrinsics == "hand-eye" else "from the board lying on the support at measured poses")
    body_md = (f"Camera `{camera_name}` of `{scenario}` calibrated from {len(found)} board views "
               f"({missed} missed), Zhang's method (OpenCV).\n\n"
               + markdown_table(["", "calibrated", "truth"], rows)
               + f"\nFocal error {fields['focal_error_pct']} %, principal point {fields['principal_point_error_px']} px"
                 f" off, reprojection RMS {fields['reprojection_rms_px']} px; extrinsics {how}: "
                 f"{fields['extrinsics_error']['translation_mm']} mm, {fields['extrinsics_error']['rotation_deg']} deg "
                 f"from the truth.{support_md}\n\nCamera file: `camera.yaml` (`drake-grasp perceive --camera`); "
                 "views: `views/`.\n")
    return fields, body_md


def _ruled(X_SB: RigidTransform, rng: np.random.Generator) -> RigidTransform:
    """A mark's pose on the support as a ruler measures it: its position along the support off by MARK_SIGMA,
    its turn by MARK_YAW_SIGMA (lying flat, its height is the board's thickness)."""
    dx, dy = rng.normal(0.0, MARK_SIGMA, 2)
    return RigidTransform(RotationMatrix.MakeZRotation(rng.normal(0.0, MARK_YAW_SIGMA)) @ X_SB.rotation(),
                          X_SB.translation() + [dx, dy, 0.0])


def _annotate(rgb: np.ndarray, corners: np.ndarray) -> np.ndarray:
    import cv2

    image = np.ascontiguousarray(rgb[:, :, :3]).copy()
    for k, (u, v) in enumerate(corners):
        cv2.circle(image, (int(round(u)), int(round(v))), 3, (255, 40, 40) if k == 0 else (40, 220, 40), -1)
    return draw_text(image, f"{len(corners)} corners")
