"""``drake-grasp dataset pose-class``: pose-class's rendered database (Yu et al., Sec. IV-A; shared/DATA.md).

Each image shows one of the five objects lying (or, for the cup and the bottle, standing) on the LWA 4D's table,
anywhere on its free area in the camera's view, at a yaw inside one of the 44 pose classes, under one
illumination (:mod:`drake_grasp.scenarios.illumination`), through the colour sensor model of realistic sensing:

* **train**: every 5 deg of each class's 30 deg, under the five training lights (30 images a class, 1320);
* **test1**: every 2 deg (15 yaws a class), under the three other test lights (45 a class, 1980);
* **test2**: test1's 7 central yaws a class (21 a class, 924), marked ``central`` in the manifest.

The crop a network sees comes from the segmentation (:mod:`drake_grasp.perception.segmentation`), never from
the simulator: the largest segment's box, squared and padded, as a 46x46 grey image. An image whose object the
segmentation misses is recorded as missed, with no crop. The colour dictionary is fitted first, once, from
photographs of each object (crops of renders under the training lights) and of the empty table, and saved as
``dictionary.npz`` beside the database. Images are campaign trials: ``--workers`` and ``--resume`` work, and the
manifest is ``trials.jsonl`` (object, class, yaw, illumination, seed, split, crop file).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import AddModel, ModelDirective

from drake_grasp.catalogue import POSE_CLASS_OBJECTS
from drake_grasp.experiments.campaign import Output
from drake_grasp.grasping.pose_classes import CLASS_SPAN_DEG, pose_classes
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.segmentation import ColourDictionary, grey_world, segment
from drake_grasp.perception.sensing import EXPOSURE_RANGE, camera_colour
from drake_grasp.scenarios.illumination import TEST, TRAINING, illuminated, with_illuminations
from drake_grasp.scenarios.scenario import load_scenario
from drake_grasp.scenarios.station import Station, build_station

SCENARIO, CAMERA = "lwa4d_table", "workspace"
CROP = 46  # px, the MPCNN's input
PAD = 0.15  # of the segment's larger side, around it (without a calibrated camera)
WINDOW_M = 0.26  # m: the square of table a crop shows (the longest object, the screwdriver, is 0.23 m)
FREE_AREA = ((0.0, 0.28), (-0.16, 0.16))  # m in table::top, in front of the arm, in the camera's view
AWAY = RigidTransform([0.0, 0.0, -50.0])
# Lying on the table: the object's long axis along the world's +x at yaw 0, and its height above the top.
LYING: dict[str, tuple[RotationMatrix, float]] = {
    "box": (RotationMatrix(), 0.025),
    "screwdriver": (RotationMatrix(), 0.014),
    "pen": (RotationMatrix(), 0.006),
    "cup": (RotationMatrix.MakeYRotation(np.pi / 2) @ RotationMatrix.MakeZRotation(np.pi), 0.04),  # handle up
    "coke_bottle": (RotationMatrix.MakeYRotation(np.pi / 2), 0.033),
}
STANDING_HEIGHT = {"cup": 0.05, "coke_bottle": 0.105}


@dataclass(frozen=True)
class ImageSpec:
    trial: int
    split: str  # "train" | "test1"
    pose_class: int
    object: str
    upright: bool
    yaw_deg: float
    illumination: str
    central: bool = False  # test1's 7 central yaws of the class: test2


def design() -> list[ImageSpec]:
    """Every image of the database, numbered."""
    specs: list[ImageSpec] = []
    for split, steps, lights in (("train", np.arange(0.0, CLASS_SPAN_DEG, 5.0), TRAINING),
                                 ("test1", np.arange(1.0, CLASS_SPAN_DEG, 2.0), TEST)):
        for c in pose_classes():
            start = 0.0 if c.yaw_centre_deg is None else c.yaw_centre_deg - CLASS_SPAN_DEG / 2
            for k, step in enumerate(steps):
                for light in lights:
                    specs.append(ImageSpec(len(specs), split, c.index, c.object, c.upright, float(start + step), light,
                                           split == "test1" and 4 <= k <= 10))
    return specs


@cache
def _table_top() -> RigidTransform:
    """X_WT of the table's top (the rig's known furniture), the frame the objects lie in."""
    station = _station()
    plant = station.plant
    return plant.GetFrameByName("top", plant.GetModelInstanceByName("table")).CalcPoseInWorld(
        station.plant_context(_context()))


@cache
def _camera_position() -> np.ndarray:
    """Where the camera stands (its set-up), for the line of sight the classes' yaws are taken from."""
    return _station().camera_model(CAMERA, _context()).X_WC.translation()


def table_height() -> float:
    """The table top's height in the world."""
    return float(_table_top().translation()[2])


def workspace_roi(camera: CameraModel, margin: float = 0.06) -> np.ndarray:
    """HxW bool: the table's free area (and ``margin`` around it) as ``camera`` (calibrated) sees it."""
    X_WT = _table_top()
    (x0, x1), (y0, y1) = FREE_AREA
    corners_T = np.array([[x0 - margin, y0 - margin, 0.0], [x1 + margin, y0 - margin, 0.0],
                          [x1 + margin, y1 + margin, 0.0], [x0 - margin, y1 + margin, 0.0]])
    uv, _ = camera.project((X_WT.multiply(corners_T.T)).T)
    mask = np.zeros((camera.height, camera.width), np.uint8)
    cv2.fillConvexPoly(mask, np.rint(uv).astype(np.int32), 1)
    return mask.astype(bool)


def _context(illumination: str | None = None):
    return _built_context(illumination)


def _station(illumination: str | None = None) -> Station:
    """The table with the five objects (parked out of sight), and the camera under ``illumination`` (one
    renderer a station: a renderer updates every pose before it draws); built once a process."""
    return _built_station(illumination)


@cache
def _built_context(illumination: str | None):
    return _station(illumination).diagram.CreateDefaultContext()


@cache
def _built_station(illumination: str | None) -> Station:
    scenario = load_scenario(SCENARIO)
    if illumination is not None:
        scenario = with_illuminations(scenario, CAMERA, [illumination])
    scenario.directives = [d for d in scenario.directives if d.add_model is None or d.add_model.name != "box"]
    for name in POSE_CLASS_OBJECTS:
        scenario.directives.append(ModelDirective(add_model=AddModel(
            name=f"db_{name}", file=f"package://drake_grasp/objects/{name}.sdf")))
    return build_station(scenario, source=f"{SCENARIO} with the pose-class objects")


def _place(station: Station, context, object_name: str, upright: bool, yaw_deg: float, xy: np.ndarray) -> None:
    plant, X_WT = station.plant, _table_top()
    for name in POSE_CLASS_OBJECTS:
        body = plant.GetBodyByName("body", plant.GetModelInstanceByName(f"db_{name}"))
        if name != object_name:
            plant.SetFreeBodyPose(station.plant_context(context), body, AWAY)
            continue
        R, height = (RotationMatrix(), STANDING_HEIGHT[name]) if upright else LYING[name]
        X_TO = RigidTransform(RotationMatrix.MakeZRotation(np.radians(yaw_deg)) @ R, [xy[0], xy[1], height])
        plant.SetFreeBodyPose(station.plant_context(context), body, X_WT @ X_TO)


def line_of_sight_offset_deg(xy: np.ndarray) -> float:
    """How far the camera's line of sight to the table point ``xy`` (table::top) turns from its line of sight to
    the free area's centre (deg, about the vertical): a class is a yaw relative to the line of sight, what an
    image can show, and equals the world yaw at the centre."""
    X_WT, p_WC = _table_top(), _camera_position()
    centre = np.array([np.mean(FREE_AREA[0]), np.mean(FREE_AREA[1]), 0.0])

    def bearing(p_T: np.ndarray) -> float:
        d = X_WT @ p_T - p_WC
        return float(np.degrees(np.arctan2(d[1], d[0])))

    return bearing(np.array([xy[0], xy[1], 0.0])) - bearing(centre)


def render(spec_object: str, upright: bool, yaw_deg: float, illumination: str, rng: np.random.Generator,
           kinds: tuple[str, ...] = ("rgb",)) -> dict[str, np.ndarray]:
    """One view of the object at a random spot of the free area, at ``yaw_deg`` from the camera's line of sight
    (:func:`line_of_sight_offset_deg`), through the colour sensor model."""
    station, context = _station(illumination), _context(illumination)
    xy = np.array([rng.uniform(*FREE_AREA[0]), rng.uniform(*FREE_AREA[1])])
    _place(station, context, spec_object, upright, yaw_deg + line_of_sight_offset_deg(xy), xy)
    images = station.render(illuminated(CAMERA, illumination), context, ("rgb",))
    images["rgb"] = camera_colour(images["rgb"], rng, rng.uniform(*EXPOSURE_RANGE))
    if "label" in kinds:
        images["label"] = station.render(CAMERA, context, ("label",))["label"]
    return images


def fit_dictionary(seed: int, camera: CameraModel | None = None, views_per_light: int = 3) -> ColourDictionary:
    """The colour dictionary from photographs of each object under the training lights (the object's crop,
    cut with the render's label as a photographer frames it) and of the empty table (its free area as the
    calibrated ``camera`` sees it, where the segmentation looks; the whole frame without one), white-balanced."""
    rng = np.random.default_rng([seed, 10 ** 6])
    station = _station()
    objects, background = [], []
    for name in POSE_CLASS_OBJECTS:
        body = int(station.plant.GetBodyByName("body", station.plant.GetModelInstanceByName(f"db_{name}")).index())
        for light in TRAINING:
            for _ in range(views_per_light):
                images = render(name, False, rng.uniform(0, 360), light, rng, ("rgb", "label"))
                ys, xs = np.nonzero(images["label"] == body)
                if len(ys):
                    objects.append(grey_world(images["rgb"])[ys.min():ys.max() + 1, xs.min():xs.max() + 1])
    r0, c0, h, w = 0, 0, station.cameras[CAMERA].height, station.cameras[CAMERA].width
    if camera is not None:
        rows, cols = np.nonzero(workspace_roi(camera))
        r0, c0, h, w = rows.min(), cols.min(), rows.max() - rows.min() + 1, cols.max() - cols.min() + 1
    for light in TRAINING:
        empty, context = _station(light), _context(light)
        _place(empty, context, "", False, 0.0, np.zeros(2))
        frame = grey_world(camera_colour(empty.render(illuminated(CAMERA, light), context, ("rgb",))["rgb"], rng,
                                         rng.uniform(*EXPOSURE_RANGE)))
        background += [frame[r0 + i * h // 3:r0 + (i + 1) * h // 3, c0 + j * w // 3:c0 + (j + 1) * w // 3]
                       for i in range(3) for j in range(3)]
    return ColourDictionary.fit(objects, background, seed=seed, white_balance=True)


def crop(rgb: np.ndarray, dictionary: ColourDictionary, roi: np.ndarray | None = None,
         camera: CameraModel | None = None, table_height: float | None = None) -> tuple[np.ndarray | None, dict[str, Any]]:
    """The 46x46 grey crop of the frame's largest segment within ``roi`` (None when nothing is segmented): with
    the calibrated ``camera`` and the table's height, a WINDOW_M square of the table about the segment's centre
    (the same scale whatever part of the object a light lets the segmentation find), else the segment's box,
    squared and padded."""
    window, details = _segment_window(rgb, dictionary, roi, camera, table_height)
    if window is None:
        return None, details
    return _cut(cv2.cvtColor(np.ascontiguousarray(rgb[:, :, :3]), cv2.COLOR_RGB2GRAY), window), details


def _segment_window(rgb: np.ndarray, dictionary: ColourDictionary, roi: np.ndarray | None,
                    camera: CameraModel | None, table_height: float | None
                    ) -> tuple[tuple[int, int, int] | None, dict[str, Any]]:
    """(x0, y0, side) of :func:`crop`'s window in the frame, and the segmentation's details."""
    segments = segment(rgb, dictionary, roi=roi)
    if not segments:
        return None, {"segments": 0}
    s = segments[0]
    x, y, w, h = s.box
    cx, cy = x + w / 2, y + h / 2
    side = int(np.ceil(max(w, h) * (1 + 2 * PAD)))
    if camera is not None and table_height is not None:
        p = camera.ray_to_plane(np.array([[cx, cy]]), table_height)[0]
        if np.all(np.isfinite(p)):
            side = int(np.ceil(camera.fx * WINDOW_M / np.linalg.norm(p - camera.X_WC.translation())))
    return (int(round(cx - side / 2)), int(round(cy - side / 2)), side), {
        "segments": len(segments), "box": [x, y, w, h], "centroid_uv": list(s.centroid_uv)}


def _cut(image: np.ndarray, window: tuple[int, int, int]) -> np.ndarray:
    """``image``'s square ``window`` (edges replicated beyond the frame) at CROP x CROP."""
    x0, y0, side = window
    padded = cv2.copyMakeBorder(image, side, side, side, side, cv2.BORDER_REPLICATE)
    return cv2.resize(padded[y0 + side:y0 + 2 * side, x0 + side:x0 + 2 * side], (CROP, CROP),
                      interpolation=cv2.INTER_AREA)


@cache
def _dictionary(path: str) -> ColourDictionary:
    return ColourDictionary.load(path)


@cache
def _roi(camera_path: str) -> np.ndarray:
    return workspace_roi(CameraModel.from_yaml(camera_path))


@cache
def _camera(camera_path: str) -> CameraModel:
    return CameraModel.from_yaml(camera_path)



def image_task(spec: ImageSpec, seed: int, dictionary_path: str, camera_path: str) -> Output:
    """The campaign task of one database image: its manifest record and its crop (segmented within the free
    area as the calibrated camera ``camera_path`` sees it), with the same window in colour beside it
    (``colour_crop``: what training's colour-temperature augmentation tints before it turns the crop grey)."""
    rng = np.random.default_rng([seed, spec.trial])
    rgb = render(spec.object, spec.upright, spec.yaw_deg, spec.illumination, rng)["rgb"]
    window, details = _segment_window(rgb, _dictionary(dictionary_path), _roi(camera_path), _camera(camera_path),
                                      table_height())
    record = {"trial": spec.trial, "seed": seed, "split": spec.split, "object": spec.object,
              "class": spec.pose_class, "upright": spec.upright, "yaw_deg": spec.yaw_deg,
              "illumination": spec.illumination, "central": spec.central, "outcome": "missed" if window is None
              else "crop", "crop": None if window is None else f"crops/{spec.split}/{spec.trial:05d}.png",
              "colour_crop": None if window is None else f"crops/{spec.split}/{spec.trial:05d}_rgb.png",
              "wall_time_s": 0.0, **details}
    if window is None:
        return Output(record, {})
    colour = np.ascontiguousarray(rgb[:, :, :3])
    return Output(record, {record["crop"]: _cut(cv2.cvtColor(colour, cv2.COLOR_RGB2GRAY), window),
                           record["colour_crop"]: _cut(colour, window)})


def failed_image(spec: ImageSpec, reason: str, seed: int) -> dict[str, Any]:
    return {"trial": spec.trial, "seed": seed, "split": spec.split, "object": spec.object, "class": spec.pose_class,
            "outcome": "error", "reason": reason, "crop": None, "wall_time_s": 0.0}


def run_dataset(out: Path, seed: int, *, workers: int = 1, backend: str = "local", resume: bool = False,
                limit: int | None = None) -> tuple[dict[str, Any], str]:
    """Calibrate the camera, fit the colour dictionary, then render the database's images (the first ``limit``
    of the design, spread over it, when given) through the campaign runner."""
    from collections import Counter
    from functools import partial

    from drake_grasp.experiments.calibrate import run_calibration
    from drake_grasp.experiments.campaign import run_campaign

    camera_path = out / "calibration" / "camera.yaml"
    if not (resume and camera_path.is_file()):
        run_calibration(SCENARIO, CAMERA, out / "calibration", seed=seed)
    dictionary_path = out / "dictionary.npz"
    if not (resume and dictionary_path.is_file()):
        fit_dictionary(seed, CameraModel.from_yaml(camera_path)).save(dictionary_path)
    specs = design()
    if limit is not None:
        specs = specs[::max(1, len(specs) // limit)][:limit]
    records = run_campaign(partial(image_task, seed=seed, dictionary_path=str(dictionary_path),
                                   camera_path=str(camera_path)), specs, out, partial(failed_image, seed=seed),
                           workers=workers, backend=backend, resume=resume, expect={"seed": seed})
    counts = Counter((r["split"], r["outcome"]) for r in records)
    fields = {"images": len(records), "classes": len(pose_classes()),
              "splits": {split: {"images": sum(n for (s, _), n in counts.items() if s == split),
                                 "crops": counts.get((split, "crop"), 0), "missed": counts.get((split, "missed"), 0)}
                         for split in ("train", "test1")},
              "test2_images": sum(1 for r in records if r.get("central")), "dictionary": str(dictionary_path),
              "camera": str(camera_path)}
    body = (f"pose-class database: {len(records)} images of {fields['classes']} classes "
            f"(train {fields['splits']['train']}, test I {fields['splits']['test1']}, test II "
            f"{fields['test2_images']} of test I's central yaws); crops from the segmentation in `crops/`, manifest "
            "`trials.jsonl`, colour dictionary `dictionary.npz`, calibrated camera `calibration/camera.yaml`.\n")
    return fields, body
