"""``drake-grasp dataset pose-class``: pose-class's rendered database (Yu et al., Sec. IV-A; shared/DATA.md).

Each image shows one of the five objects lying (or, for the cup and the bottle, standing) on the LWA 4D's table,
anywhere on its free area in the camera's view, at a yaw inside one of the 44 pose classes, under one
illumination (:mod:`drake_grasp.scenarios.illumination`), through the colour sensor model of realistic sensing:

* **train**: every 5 deg of each class's 30 deg, under the five training lights (30 images a class, 1320);
* **test1**: every 2 deg (15 yaws a class), under the three other test lights (45 a class, 1980);
* **test2**: test1's 7 central yaws a class (21 a class, 924), marked ``central`` in the manifest.

The crop a network sees comes from the segmentation (:mod:`drake_grasp.perception.segmentation`), never from
the simulator: a fixed square of the table about the largest segment, seen from above
(:func:`drake_grasp.perception.pose_classifier.crop_corners`), as a 46x46 grey image. An image whose object the
segmentation misses is recorded as missed, with no crop. The segmentation's colour dictionary is the shipped one
(``models/pose_class/dictionary.npz``, fitted once, as the live pipeline uses it), copied beside the database as
``dictionary.npz``; with ``fit_dictionary`` (``--fit-dictionary``: other objects, other lights) one is fitted from
the seed first, from photographs of each object (crops of renders under the training lights) and of the empty
table. The camera is calibrated from the seed's own checkerboard views (hand-eye by the arm), and the
table measured with it (``calibration/table.json``): the crops' window and the free area rest on that table. Images are campaign trials: ``--workers`` and ``--resume`` work, and the
manifest is ``trials.jsonl`` (object, class, yaw, illumination, seed, split, crop file).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context

from drake_grasp.campaigns.campaign import Output
from drake_grasp.catalogue import POSE_CLASS_OBJECTS
from drake_grasp.io import write_json
from drake_grasp.learning.data.pose_database import TABLE
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.pose_classes import CLASS_SPAN_DEG, pose_classes
from drake_grasp.perception.pose_classifier import VIEW, crop_corners, cut
from drake_grasp.perception.segmentation import ColourDictionary, grey_world, segment
from drake_grasp.perception.sensing import EXPOSURE_RANGE, camera_colour
from drake_grasp.pipelines.pose_class.trial import (
    CAMERA,
    FREE_AREA,
    SCENARIO,
    SHIPPED_DICTIONARY,
    free_area_roi,
    line_of_sight_turn,
    measured_table,
    object_pose,
    pose_class_station,
    set_objects,
    table_top,
)
from drake_grasp.scenarios.illumination import TEST, TRAINING, lights_of
from drake_grasp.scenarios.station import Station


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
    lights: str = ""  # a user's test light (its LightParameters' YAML text); "": the shipped one of that name


def design(test_lights: dict[str, str] | None = None) -> list[ImageSpec]:
    """Every image of the database, numbered; test I under the three test lights or a user's (``test_lights``:
    name -> LightParameters' YAML text)."""
    specs: list[ImageSpec] = []
    for split, steps, lights in (("train", np.arange(0.0, CLASS_SPAN_DEG, 5.0), dict.fromkeys(TRAINING, "")),
                                 ("test1", np.arange(1.0, CLASS_SPAN_DEG, 2.0), test_lights or dict.fromkeys(TEST, ""))):
        for c in pose_classes():
            start = 0.0 if c.yaw_centre_deg is None else c.yaw_centre_deg - CLASS_SPAN_DEG / 2
            for k, step in enumerate(steps):
                for light, parameters in lights.items():
                    specs.append(ImageSpec(len(specs), split, c.index, c.object, c.upright, float(start + step), light,
                                           split == "test1" and 4 <= k <= 10, parameters))
    return specs


@cache
def _table_top() -> RigidTransform:
    """X_WT of the table's top in the plant, the frame the objects are laid in (the truth: placing only)."""
    return table_top(_station(), _context())


@cache
def _camera_position() -> np.ndarray:
    """Where the camera stands (its set-up), for the line of sight the classes' yaws are taken from."""
    return _station().camera_model(CAMERA, _context()).X_WC.translation()


def workspace_roi(camera_path: str | Path) -> np.ndarray:
    """HxW bool: the table's free area as the calibrated camera of ``camera_path`` sees it on the table it
    measured (:func:`pose_class.free_area_roi`)."""
    return free_area_roi(CameraModel.from_yaml(camera_path), measured_table(camera_path))


def _context(illumination: str | None = None, lights: str = "") -> Context:
    return _lit_context(illumination, lights)


def _station(illumination: str | None = None, lights: str = "") -> Station:
    """The pipeline's station (the table with the five objects, parked out of sight) with the camera lit by
    ``illumination`` (a user's ``lights`` when given; one renderer a station: a renderer updates every pose
    before it draws); once a process."""
    return _lit_station(illumination, lights)


@cache  # keyed by the arguments as given: _station() and _station(None, "") share one
def _lit_context(illumination: str | None, lights: str) -> Context:
    return _station(illumination, lights).diagram.CreateDefaultContext()


@cache
def _lit_station(illumination: str | None, lights: str) -> Station:
    return pose_class_station(illumination, lights=lights)


def _place(station: Station, context: Context, object_name: str, upright: bool, yaw_deg: float,
           xy: np.ndarray) -> None:
    """Object ``object_name`` (none: "") at table point ``xy`` and world yaw ``yaw_deg``, the others parked."""
    poses = {} if not object_name else {
        object_name: object_pose(_table_top(), object_name, upright, np.radians(yaw_deg), xy)}
    set_objects(station, context, poses)


def line_of_sight_offset_deg(xy: np.ndarray) -> float:
    """How far the camera's line of sight to the table point ``xy`` (table::top) turns from its line of sight to
    the free area's centre (deg, about the vertical): a class is a yaw relative to the line of sight, what an
    image can show, and equals the world yaw at the centre."""
    return line_of_sight_turn(_camera_position(), _table_top(), xy)


def render(spec_object: str, upright: bool, yaw_deg: float, illumination: str, rng: np.random.Generator,
           kinds: tuple[str, ...] = ("rgb",), lights: str = "") -> dict[str, np.ndarray]:
    """One view of the object at a random spot of the free area, at ``yaw_deg`` from the camera's line of sight
    (:func:`line_of_sight_offset_deg`), through the colour sensor model."""
    station, context = _station(illumination, lights), _context(illumination, lights)
    xy = np.array([rng.uniform(*FREE_AREA[0]), rng.uniform(*FREE_AREA[1])])
    _place(station, context, spec_object, upright, yaw_deg + line_of_sight_offset_deg(xy), xy)
    images = station.render(CAMERA, context, ("rgb",))
    images["rgb"] = camera_colour(images["rgb"], rng, rng.uniform(*EXPOSURE_RANGE))
    if "label" in kinds:
        images["label"] = station.render(CAMERA, context, ("label",))["label"]
    return images


def generated_lights(rng: np.random.Generator, count: int) -> dict[str, str]:
    """``count`` lamps of a kind no training light is, for a colour dictionary's photographs: each a spot (cone
    25-45 deg, aimed at the table's middle, on its top) or a bare bulb, 1.3-2.2 m over the floor above the table, of
    intensity 0.6-1.3 and a tint up to 30 % off white in any hue, with a dim directional fill from above or the
    camera. Named ``lamp<k>``, each as its lights' YAML text (:func:`lights_of`)."""
    lights = {}
    for k in range(count):
        position = [rng.uniform(-0.4, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(1.3, 2.2)]
        tint = 1.0 - rng.uniform(0.0, 0.3) * rng.uniform(0.0, 1.0, 3)
        tint /= tint.max()
        lamp = {"type": "spot" if k % 2 == 0 else "point", "frame": "world", "intensity": rng.uniform(0.6, 1.3),
                "position": position, "attenuation_values": [1.0, 0.0, 0.0],
                "color": {"rgba": [*tint.tolist(), 1.0]}}
        if lamp["type"] == "spot":
            aim = np.array([rng.uniform(0.0, 0.3), rng.uniform(-0.2, 0.2), _table_top().translation()[2]])
            lamp |= {"direction": (aim - position).tolist(), "cone_angle": rng.uniform(25.0, 45.0)}
        from_camera = bool(rng.integers(2))
        fill = {"type": "directional", "frame": "camera" if from_camera else "world",
                "intensity": rng.uniform(0.1, 0.25), "direction": [0.0, 0.0, 1.0 if from_camera else -1.0]}
        lights[f"lamp{k}"] = yaml.safe_dump([lamp, fill], sort_keys=True)
        lights_of(f"lamp{k}", lights[f"lamp{k}"])  # a valid light set, or an error naming the lamp
    return lights


DICTIONARY_LAMPS = 6  # lamps beyond the training lights that a dictionary's photographs are taken under
DICTIONARY_CENTRES = 45  # K-means centres (the paper's m = 30 covers its lights; the lamps' colours want more)


def fitted_dictionary(seed: int, camera_path: str | Path | None = None, views_per_light: int = 3) -> ColourDictionary:
    """The colour dictionary from photographs of each object under the training lights and DICTIONARY_LAMPS
    lamps of other kinds (spots and bulbs, :func:`generated_lights` from the seed; never a test light) (the
    object's crop, cut with the render's label as a photographer frames it) and of the empty table (its free area
    as the calibrated camera of ``camera_path`` sees it, where the segmentation looks; the whole frame without
    one), white-balanced."""
    rng = np.random.default_rng([seed, 10 ** 6])
    station = _station()
    lights = {**dict.fromkeys(TRAINING, ""), **generated_lights(np.random.default_rng([seed, 10 ** 6 + 1]),
                                                                 DICTIONARY_LAMPS)}
    objects, background = [], []
    for name in POSE_CLASS_OBJECTS:
        body = int(station.plant.GetBodyByName("body", station.plant.GetModelInstanceByName(name)).index())
        for light, text in lights.items():
            for _ in range(views_per_light):
                images = render(name, False, rng.uniform(0, 360), light, rng, ("rgb", "label"), lights=text)
                ys, xs = np.nonzero(images["label"] == body)
                if len(ys):
                    objects.append(grey_world(images["rgb"])[ys.min():ys.max() + 1, xs.min():xs.max() + 1])
    r0, c0, h, w = 0, 0, station.cameras[CAMERA].height, station.cameras[CAMERA].width
    if camera_path is not None:
        rows, cols = np.nonzero(workspace_roi(camera_path))
        r0, c0, h, w = rows.min(), cols.min(), rows.max() - rows.min() + 1, cols.max() - cols.min() + 1
    for light, text in lights.items():
        empty, context = _station(light, text), _context(light, text)
        _place(empty, context, "", False, 0.0, np.zeros(2))
        frame = grey_world(camera_colour(empty.render(CAMERA, context, ("rgb",))["rgb"], rng,
                                         rng.uniform(*EXPOSURE_RANGE)))
        background += [frame[r0 + i * h // 3:r0 + (i + 1) * h // 3, c0 + j * w // 3:c0 + (j + 1) * w // 3]
                       for i in range(3) for j in range(3)]
    return ColourDictionary.fit(objects, background, m=DICTIONARY_CENTRES, seed=seed, white_balance=True)


def crop(rgb: np.ndarray, dictionary: ColourDictionary, roi: np.ndarray | None = None,
         camera: CameraModel | None = None, table_height: float | None = None) -> tuple[np.ndarray | None, dict[str, Any]]:
    """The 46x46 grey crop of the frame's largest segment within ``roi`` (None when nothing is segmented): with
    the calibrated ``camera`` and the table's height, a fixed square of the table about the segment's centre
    seen from above (the same scale whatever part of the object a light lets the segmentation find), else the
    segment's box, squared and padded (:func:`pose_class.crop_corners`)."""
    window, details = _segment_window(rgb, dictionary, roi, camera, table_height)
    if window is None:
        return None, details
    return cut(cv2.cvtColor(np.ascontiguousarray(rgb[:, :, :3]), cv2.COLOR_RGB2GRAY), window), details


def _segment_window(rgb: np.ndarray, dictionary: ColourDictionary, roi: np.ndarray | None,
                    camera: CameraModel | None, table_height: float | None
                    ) -> tuple[np.ndarray | None, dict[str, Any]]:
    """The image corners of :func:`crop`'s window in the frame (:func:`pose_class.crop_corners` of the largest
    segment), and the segmentation's details."""
    segments = segment(rgb, dictionary, roi=roi)
    if not segments:
        return None, {"segments": 0}
    s = segments[0]
    return crop_corners(s, camera, table_height), {
        "segments": len(segments), "box": list(s.box), "centroid_uv": list(s.centroid_uv)}


@cache
def _dictionary(path: str) -> ColourDictionary:
    return ColourDictionary.load(path)


@cache
def _roi(camera_path: str) -> np.ndarray:
    return workspace_roi(camera_path)


@cache
def _camera(camera_path: str) -> CameraModel:
    return CameraModel.from_yaml(camera_path)


@cache
def _table_height(camera_path: str) -> float:
    """The table's height as the calibration of ``camera_path`` measured it."""
    return float(measured_table(camera_path).translation()[2])



def image_task(spec: ImageSpec, seed: int, dictionary_path: str, camera_path: str) -> Output:
    """The campaign task of one database image: its manifest record and its crop (segmented within the free
    area as the calibrated camera ``camera_path`` sees it), with the same window in colour beside it
    (``colour_crop``: what training's colour-temperature augmentation tints before it turns the crop grey)."""
    rng = np.random.default_rng([seed, spec.trial])
    rgb = render(spec.object, spec.upright, spec.yaw_deg, spec.illumination, rng, lights=spec.lights)["rgb"]
    window, details = _segment_window(rgb, _dictionary(dictionary_path), _roi(camera_path), _camera(camera_path),
                                      _table_height(camera_path))
    record = {"trial": spec.trial, "seed": seed, "split": spec.split, "object": spec.object,
              "class": spec.pose_class, "upright": spec.upright, "yaw_deg": spec.yaw_deg,
              "illumination": spec.illumination, "central": spec.central, "outcome": "missed" if window is None
              else "crop", "crop": None if window is None else f"crops/{spec.split}/{spec.trial:05d}.png",
              "colour_crop": None if window is None else f"crops/{spec.split}/{spec.trial:05d}_rgb.png",
              "view": VIEW, "wall_time_s": 0.0, **details}
    if window is None:
        return Output(record, {})
    colour = np.ascontiguousarray(rgb[:, :, :3])
    return Output(record, {record["crop"]: cut(cv2.cvtColor(colour, cv2.COLOR_RGB2GRAY), window),
                           record["colour_crop"]: cut(colour, window)})


def failed_image(spec: ImageSpec, reason: str, seed: int) -> dict[str, Any]:
    return {"trial": spec.trial, "seed": seed, "split": spec.split, "object": spec.object, "class": spec.pose_class,
            "outcome": "error", "reason": reason, "crop": None, "wall_time_s": 0.0}


def run_dataset(out: Path, seed: int, *, workers: int = 1, backend: str = "local", resume: bool = False,
                limit: int | None = None, fit_dictionary: bool = False, test_lights: dict[str, str] | None = None
                ) -> tuple[dict[str, Any], str]:
    """Calibrate the camera, take the shipped colour dictionary (or, with ``fit_dictionary``, fit one from the
    seed), then render the database's images (the first ``limit`` of the design, spread over it, when given)
    through the campaign runner."""
    from collections import Counter
    from functools import partial

    from drake_grasp.campaigns.campaign import run_campaign
    from drake_grasp.trials.calibration import run_calibration

    camera_path = out / "calibration" / "camera.yaml"
    calibration_report = out / "calibration" / "calibration.json"  # its figures against the truth
    if not (resume and camera_path.is_file() and calibration_report.is_file()):
        write_json(calibration_report, run_calibration(SCENARIO, CAMERA, out / "calibration", seed=seed)[0])
    calibration = json.loads(calibration_report.read_text())
    dictionary_path = out / "dictionary.npz"
    if not (resume and dictionary_path.is_file()):
        dictionary = (fitted_dictionary(seed, camera_path) if fit_dictionary
                      else ColourDictionary.load(SHIPPED_DICTIONARY))
        dictionary.save(dictionary_path)
    specs = design(test_lights)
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
              "dictionary_fitted": fit_dictionary,
              "camera": str(camera_path), "table": str(camera_path.with_name(TABLE)),
              "camera_error": calibration["extrinsics_error"],
              "table_height_error_mm": calibration["support"]["height_error_mm"],
              "lights": {split: sorted({r["illumination"] for r in records if r["split"] == split and "illumination" in r})
                         for split in ("train", "test1")}}
    body = (f"pose-class database: {len(records)} images of {fields['classes']} classes "
            f"(train {fields['splits']['train']}, test I {fields['splits']['test1']}, test II "
            f"{fields['test2_images']} of test I's central yaws); training lights {', '.join(fields['lights']['train'])}"
            f", test lights {', '.join(fields['lights']['test1'])}; crops from the segmentation in `crops/`, manifest "
            "`trials.jsonl`, colour dictionary `dictionary.npz`, calibrated camera `calibration/camera.yaml` and the "
            f"table it measured `calibration/table.json` ({fields['table_height_error_mm']} mm from the truth in "
            f"height; the camera {fields['camera_error']['translation_mm']} mm, {fields['camera_error']['rotation_deg']}"
            " deg: `calibration/calibration.json`).\n")
    return fields, body
