"""``drake-grasp dataset grasp-rectangle``: a synthetic Cornell-format grasp dataset rendered on the arm5's bench.

Each image is a scene on the bench (``arm5_bench``, the arm at its default posture) seen by the overhead camera
105 cm above it: one object (60 % of the scenes) or 2-4, separated by 4-30 mm, at random yaws, the first one's
centre in the presented area (:data:`grasp_rectangle.WORKSPACE_B`) and the others' around it within the region
perception looks at (``ROI_MARGIN``), resting on the bench top in their analytic stable
pose (no physics), lit by the scenario's light or one of :mod:`drake_grasp.scenarios.illumination`'s, through
realistic sensing's sensor models (:func:`~drake_grasp.perception.sensing.camera_colour` and
:func:`~drake_grasp.perception.sensing.kinect_depth`, seeded by the image). The objects are ``--objects``
procedural shapes (:mod:`drake_grasp.assets.shapes`, default 240, of every family or ``families``) and, unless
left out, the paper's five objects. Each station's batch of scenes lies on a cloth of a random colour, or on the
bare bench (a third of them), for appearance variety; the camera is the bench's or a :class:`DatasetCamera` (another
height, focal length and tilt), its intrinsics written to ``camera.yaml``.

Labels come from the geometry (:mod:`drake_grasp.grasping.rectangle_labels`, with the simulator's truth: the
objects' collision primitives at their poses, projected with the true camera). A sample of them (every
``check_every``-th image, up to two positives and two negatives each) is tried in Drake by the arm5's gripper on
an x-y-z-yaw gantry over the same scene (the objects on a rubber mat on the bench): opened to the rectangle's
opening and turned to its angle over its centre, lowered until the fingertips are 3 mm above the bench, closed
and lifted 5 cm; held when the object rose with it. The agreement (positive and held, negative and not held) is
reported.

Object ids (``z.txt``, for the object-wise split): shapes are grouped four by four in index order (the paper's
five objects are one group); a multi-object scene draws all its objects from one group, and an image's object
id is its group (``g000``, ``g001``, ...), so no shape is on both sides of an object-wise split.

Layout of DIR::

    01/pcd0100r.png pcd0100cpos.txt pcd0100cneg.txt pcd0100d.tiff   Cornell's files, 100 images a folder
    camera.yaml                                                     the camera (intrinsics, pose)
    z.txt                                                           image number, object id (group), shapes
    shapes.json                                                     every shape: name, family, group, mass
    trials.jsonl                                                    one record an image (the campaign's)
    report.json, report.md

Images are campaign trials (``--workers``, ``--resume``); a task writes its image's Cornell files itself (the
runner's files are text or PNG, and the depth is a float TIFF). A worker builds one station per batch of three
groups (their shapes loaded, those not in the scene parked out of view) and renders that batch's images with it.
"""

from __future__ import annotations

import colorsys
import copy
import tempfile
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from functools import cache, lru_cache, partial
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydrake.common.schema import Transform
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import AddModel, AddWeld, ModelDirective
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context
from pydrake.systems.sensors import CameraConfig

from drake_grasp.assets.objects import FRICTION
from drake_grasp.assets.robots import ARM5_GRIPPER, GripperSpec, add_gripper
from drake_grasp.assets.sdf import Box, Hydroelastic, Joint, Link, Model, Shape
from drake_grasp.assets.shapes import DEFAULT_COUNT, FAMILIES, ShapeSpec, dataset_shapes
from drake_grasp.campaigns.campaign import Output
from drake_grasp.campaigns.report import markdown_table, median
from drake_grasp.control.drivers import GripperDriver, RobotDriver
from drake_grasp.errors import UserError
from drake_grasp.grasping.rectangle_labels import (
    ARM5,
    REASONS,
    Grasp,
    Item,
    body_solids,
    footprint,
    label_scene,
    placed,
    rest_height,
    support,
    to_rectangle,
)
from drake_grasp.io import atomic_write_text, write_json
from drake_grasp.learning.data.cornell import CAMERA_FILE, inpaint_depth, write_cornell_image
from drake_grasp.perception.rectangles import fold_angle
from drake_grasp.perception.sensing import EXPOSURE_RANGE, camera_colour, kinect_depth
from drake_grasp.pipelines.grasp_rectangle.trial import (
    CAMERA,
    ROI_MARGIN,
    SCENARIO,
    TABLE_III_OBJECTS,
    WORKSPACE_B,
    bench_top,
    without_own_objects,
)
from drake_grasp.poses import rest_rotation
from drake_grasp.scenarios.illumination import ILLUMINATIONS, illuminated, with_illuminations
from drake_grasp.scenarios.scenario import Scenario, load_scenario
from drake_grasp.scenarios.station import Station, build_station

GROUP = 4  # shapes an object id
BATCH_GROUPS = 3  # groups a station
IMAGES_PER_SHAPE = 3  # the default size: 3 x (240 + 5) = 735 images
SINGLE = 0.6  # of the scenes show one object
MAX_OBJECTS = 4
GAP = (0.004, 0.03)  # m between two objects' footprints in a scene
LIGHTS = ("scenario", *ILLUMINATIONS)
ATTEMPTS = 6  # scenes drawn for an image until one has a positive grasp
CHECK_EVERY = 10  # every 10th image has its labels tried in simulation
CHECKS = 2  # positives and as many negatives tried an image
LIFT = 0.05  # m the simulated gripper lifts
MAT = (0.4, 0.5, 0.01)  # m: the check rig's rubber mat on the bench
CHECK_STEP = 0.002  # s: the check rig's plant step (SAP: stable; the same outcomes as 1 ms, in half the time)
HELD = 0.5  # of the lift the object must rise to be held (a little tilted between the fingers is held)
FIRST_NUMBER = 100  # Cornell's numbering starts at pcd0100 in folder 01


@dataclass(frozen=True)
class ImageSpec:
    trial: int
    batch: int  # the station that renders it
    group: int  # the object id
    shapes: tuple[int, ...]  # the group's shapes (indices of dataset_shapes), in the order the scene tries them
    count: int  # objects in the scene
    illumination: str
    check: bool  # its labels tried in simulation


@dataclass(frozen=True)
class DatasetCamera:
    """The camera a dataset is rendered through in place of the bench's own overhead one: ``height_m`` above the
    bench, aimed at the presented area's centre, tilted ``tilt_deg`` from straight down (from the arm's right,
    about the bench's x, so that the arm does not hide the area), ``focal_px`` on the same 640x480 sensor."""

    height_m: float
    focal_px: float
    tilt_deg: float = 0.0

    def __post_init__(self) -> None:
        if not 0.45 <= self.height_m <= 2.0:
            raise UserError(f"--camera-height must be 0.45-2 m (got {self.height_m})")
        if not 100.0 <= self.focal_px <= 3000.0:
            raise UserError(f"--focal must be 100-3000 px (got {self.focal_px})")
        if not 0.0 <= self.tilt_deg <= 40.0:
            raise UserError(f"--tilt must be 0-40 deg (got {self.tilt_deg})")

    def configure(self, config: CameraConfig) -> CameraConfig:
        """``config`` (the overhead camera's, looking straight down) moved and refocused."""
        t = np.radians(self.tilt_deg)
        centre = np.mean(WORKSPACE_B, axis=1)
        R_TB = RotationMatrix.MakeXRotation(t) @ config.X_PB.GetDeterministicValue().rotation()
        p_TB = [centre[0], centre[1] - self.height_m * np.tan(t), self.height_m]
        moved = copy.deepcopy(config)
        moved.X_PB = Transform(RigidTransform(R_TB, p_TB))
        moved.X_PB.base_frame = "bench::top"
        moved.focal = CameraConfig.FocalLength(x=self.focal_px, y=self.focal_px)
        return moved

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class DatasetOptions:
    """What a dataset is made of: ``objects`` generated shapes of ``families``, the paper's five objects or not,
    through ``camera`` (None: the bench's overhead camera)."""

    objects: int = DEFAULT_COUNT
    families: tuple[str, ...] = FAMILIES
    paper_objects: bool = True
    camera: DatasetCamera | None = None

    def record(self) -> dict[str, Any]:
        """The fields every record carries (a resumed run must match them)."""
        return {"dataset_objects": self.objects, "dataset_families": list(self.families),
                "paper_objects": self.paper_objects, "camera": None if self.camera is None else self.camera.as_dict()}


def groups(options: DatasetOptions) -> list[tuple[int, ...]]:
    """The shape indices of each object id: the generated shapes four by four, then the paper's five."""
    n = options.objects
    generated = [tuple(range(k, min(k + GROUP, n))) for k in range(0, n, GROUP)]
    return generated + ([tuple(range(n, n + len(TABLE_III_OBJECTS)))] if options.paper_objects else [])


def batches(options: DatasetOptions) -> list[tuple[int, ...]]:
    """The group indices of each station."""
    n = len(groups(options))
    return [tuple(range(k, min(k + BATCH_GROUPS, n))) for k in range(0, n, BATCH_GROUPS)]


def design(seed: int, options: DatasetOptions = DatasetOptions(), images: int | None = None,
           check_every: int = CHECK_EVERY) -> list[ImageSpec]:
    """Every image: the batches in turn, each with its share of the images by shape count (``images`` in all,
    default 3 a shape), its groups round-robin, the first object of a scene round-robin in its group."""
    by_group = groups(options)
    shapes_of = [sum(len(by_group[g]) for g in batch) for batch in batches(options)]
    total = images if images is not None else IMAGES_PER_SHAPE * sum(shapes_of)
    share = np.array(shapes_of, float) * total / sum(shapes_of)
    counts = np.floor(share).astype(int)
    counts[np.argsort(counts - share)[:total - counts.sum()]] += 1  # largest remainders
    specs: list[ImageSpec] = []
    for b, (batch, n) in enumerate(zip(batches(options), counts)):
        for j in range(n):
            trial = len(specs)
            rng = np.random.default_rng([seed, trial, 1])
            group = batch[j % len(batch)]
            members = by_group[group]
            first = (j // len(batch)) % len(members)
            count = 1 if rng.uniform() < SINGLE or len(members) == 1 else int(
                rng.integers(2, min(MAX_OBJECTS, len(members)) + 1))
            specs.append(ImageSpec(trial, b, group, members[first:] + members[:first], count,
                                   str(rng.choice(LIGHTS)), trial % check_every == 0))
    return specs


@cache
def _shapes(seed: int, options: DatasetOptions) -> list[ShapeSpec]:
    """The dataset's shapes: the generated ones, then the paper's five (unless left out)."""
    return dataset_shapes(seed, options.objects, TABLE_III_OBJECTS if options.paper_objects else (), options.families)


@cache
def _sdf_folder() -> tempfile.TemporaryDirectory:
    """Where this process writes the generated shapes' SDF files (removed when it exits)."""
    return tempfile.TemporaryDirectory(prefix="drake_grasp_shapes_")


def _model_file(shape: ShapeSpec) -> str:
    if shape.file is not None:
        return shape.file
    path = Path(_sdf_folder().name) / f"{shape.name}.sdf"
    if not path.is_file():
        atomic_write_text(path, shape.sdf())
    return f"file://{path}"


def _add_shapes(scenario: Scenario, shapes: tuple[ShapeSpec, ...]) -> Scenario:
    scenario = without_own_objects(scenario)
    scenario.directives += [ModelDirective(add_model=AddModel(name=s.name, file=_model_file(s))) for s in shapes]
    return scenario


@dataclass(frozen=True)
class Resting:
    """A shape at rest on the bench, before its yaw and position: its orientation R_TB and height, its
    footprint about its origin, its top's height and its centre of mass in B."""

    R_TB: RotationMatrix
    height: float
    footprint: Any
    top: float
    p_BCm: np.ndarray


@dataclass
class Rig:
    station: Station
    context: Context
    X_WT: RigidTransform  # the bench top
    resting: dict[str, Resting]


def _resting(station: Station, context: Context, shapes: tuple[ShapeSpec, ...]) -> dict[str, Resting]:
    plant, inspector = station.plant, station.scene_graph.model_inspector()
    out = {}
    for shape in shapes:
        body = plant.GetBodyByName("body", plant.GetModelInstanceByName(shape.name))
        solids = body_solids(plant, inspector, body)
        R = rest_rotation(shape.name) if shape.file else RotationMatrix()
        height = rest_height(solids, RigidTransform(R))
        out[shape.name] = Resting(R, height, footprint(solids, RigidTransform(R)),
                                  height + support(solids, RigidTransform(R), np.array([0.0, 0.0, 1.0])),
                                  body.CalcCenterOfMassInBodyFrame(station.plant_context(context)))
    return out


CLOTH = (0.6, 0.45, 0.0005)  # m: the cloth laid over the bench under a batch's scenes (visual only)
BARE = 1 / 3  # of the batches show the bench bare


def cloth_colour(seed: int, batch: int) -> tuple[float, float, float, float] | None:
    """The colour of batch ``batch``'s cloth (appearance variety: any hue, greys to saturated, dark to light), or
    None: the bare bench."""
    rng = np.random.default_rng([seed, batch, 11])
    if rng.uniform() < BARE:
        return None
    rgb = colorsys.hsv_to_rgb(rng.uniform(), rng.uniform(0.0, 0.7), rng.uniform(0.2, 0.95))
    return (*(round(c, 3) for c in rgb), 1.0)


def _cloth(rgba: tuple[float, float, float, float]) -> ModelDirective:
    shape = Shape("cloth", Box(CLOTH), (*np.mean(WORKSPACE_B, axis=1), CLOTH[2] / 2, 0.0, 0.0, 0.0), rgba,
                  collision=False)
    model = Model("cloth", links=[Link("cloth", 0.1, [shape])], comment="A cloth on the bench (visual only).")
    path = Path(_sdf_folder().name) / f"cloth_{'_'.join(f'{c:.3f}' for c in rgba)}.sdf"
    if not path.is_file():
        atomic_write_text(path, model.xml())
    return ModelDirective(add_model=AddModel(name="cloth", file=f"file://{path}"))


@lru_cache(maxsize=1)
def _render_rig(shapes: tuple[ShapeSpec, ...], camera: DatasetCamera | None,
                cloth: tuple[float, float, float, float] | None) -> Rig:
    """The bench with ``shapes`` loaded, ``cloth`` laid on it, and the overhead camera (or ``camera``) under every
    light; once a batch a process."""
    scenario = _add_shapes(load_scenario(SCENARIO), shapes)
    if cloth is not None:
        scenario.directives += [_cloth(cloth), ModelDirective(add_weld=AddWeld(parent="bench::top",
                                                                               child="cloth::cloth"))]
    if camera is not None:
        scenario.cameras = {**scenario.cameras, CAMERA: camera.configure(scenario.cameras[CAMERA])}
    scenario = with_illuminations(scenario, CAMERA)
    station = build_station(scenario, source=f"{SCENARIO} with {len(shapes)} dataset shapes")
    context = station.diagram.CreateDefaultContext()
    return Rig(station, context, bench_top(station, context), _resting(station, context, shapes))


def _pose(rig: Rig, name: str, yaw: float, xy: np.ndarray) -> RigidTransform:
    rest = rig.resting[name]
    return rig.X_WT @ RigidTransform(RotationMatrix.MakeZRotation(yaw) @ rest.R_TB, [xy[0], xy[1], rest.height])


def _scene(rig: Rig, names: list[str], rng: np.random.Generator) -> tuple[dict[str, RigidTransform], list[Item]]:
    """Yaws and positions for ``names``: the first object's centre in the presented area, the others' within the
    region perception looks at around it (ROI_MARGIN), footprints apart by a gap drawn for the scene; objects that
    find no room in 50 tries are left out."""
    gap = rng.uniform(*GAP)
    poses, items = {}, []
    for k, name in enumerate(names):
        rest = rig.resting[name]
        margin = 0.0 if k == 0 else ROI_MARGIN
        (x0, x1), (y0, y1) = ((lo - margin, hi + margin) for lo, hi in WORKSPACE_B)
        for _ in range(50):
            yaw, xy = rng.uniform(0, 2 * np.pi), rng.uniform([x0, y0], [x1, y1])
            shape = placed(rest.footprint, yaw, xy)
            if all(shape.distance(item.footprint) >= gap for item in items):
                X_WB = _pose(rig, name, yaw, xy)
                p_TCm = (rig.X_WT.inverse() @ X_WB) @ rest.p_BCm
                poses[name] = X_WB
                items.append(Item(name, shape, rest.top, (float(p_TCm[0]), float(p_TCm[1]))))
                break
    return poses, items


def _grasp_record(grasp: Grasp) -> dict[str, Any]:
    return {"object": grasp.object, "centre_m": [round(c, 5) for c in grasp.centre], "angle": round(grasp.angle, 4),
            "opening_m": round(grasp.opening, 5), "reason": grasp.reason}


def image_task(spec: ImageSpec, seed: int, options: DatasetOptions, images: int, folder: str) -> Output:
    """One image: its scene, render, labels and files (written here, in Cornell's layout under ``folder``) and,
    for a checked image, its sampled labels tried in simulation; returns its record."""
    started = time.perf_counter()
    shapes = _shapes(seed, options)
    batch = tuple(shapes[k] for g in batches(options)[spec.batch] for k in groups(options)[g])
    rig = _render_rig(batch, options.camera, cloth_colour(seed, spec.batch))
    rng = np.random.default_rng([seed, spec.trial])
    names = [shapes[k].name for k in spec.shapes]
    label_s = 0.0
    for attempt in range(ATTEMPTS):
        chosen = [names[(attempt + i) % len(names)] for i in range(spec.count)]
        poses, items = _scene(rig, chosen, rng)
        t = time.perf_counter()
        grasps = label_scene(items, rng)
        label_s += time.perf_counter() - t
        if any(g.positive for g in grasps):
            break
    t = time.perf_counter()
    rig.station.place_objects(rig.context, tuple(shape.name for shape in batch), poses)
    colour_camera = CAMERA if spec.illumination == "scenario" else illuminated(CAMERA, spec.illumination)
    rgb = camera_colour(rig.station.render(colour_camera, rig.context, ("rgb",))["rgb"], rng,
                        rng.uniform(*EXPOSURE_RANGE))
    depth = kinect_depth(rig.station.render(CAMERA, rig.context, ("depth",))["depth"], rng)
    render_s = time.perf_counter() - t
    camera = rig.station.camera_model(CAMERA, rig.context)
    if not (Path(folder) / CAMERA_FILE).is_file():
        atomic_write_text(Path(folder) / CAMERA_FILE, yaml.safe_dump(camera.to_dict(), sort_keys=False))
    positives = [g for g in grasps if g.positive]
    negatives = [g for g in grasps if not g.positive]
    number = FIRST_NUMBER + spec.trial
    subfolder = f"{number // 100:02d}"
    stem = f"{subfolder}/pcd{number:04d}"
    record: dict[str, Any] = {
        "trial": spec.trial, "seed": seed, **options.record(), "dataset_images": images,
        "object": f"g{spec.group:03d}", "image": number, "files": stem, "objects": [i.name for i in items],
        "families": [next(s.family for s in batch if s.name == i.name) for i in items],
        "illumination": spec.illumination, "attempts": attempt + 1, "positives": len(positives),
        "negatives": len(negatives), "negative_reasons": dict(Counter(g.reason for g in negatives)),
        "outcome": "labelled" if positives else "no_positive"}
    if positives:
        write_cornell_image(Path(folder) / subfolder, number, rgb,
                            [to_rectangle(g, camera, rig.X_WT) for g in positives],
                            [to_rectangle(g, camera, rig.X_WT) for g in negatives], depth=inpaint_depth(depth))
    check_s = 0.0
    if spec.check and positives:
        t = time.perf_counter()
        sample = [positives[i] for i in rng.permutation(len(positives))[:CHECKS]] + [
            negatives[i] for i in rng.permutation(len(negatives))[:CHECKS]]
        record["checks"] = [{**_grasp_record(g), "label": g.positive, "held": held,
                             "agree": held == g.positive}
                            for g in sample for held in [simulated_grasp(batch, poses, g)]]
        check_s = time.perf_counter() - t
    record["timing_s"] = {"label": round(label_s, 4), "render": round(render_s, 4), "check": round(check_s, 3)}
    record["wall_time_s"] = round(time.perf_counter() - started, 3)
    return Output(record, {})


def failed_image(spec: ImageSpec, reason: str, seed: int, options: DatasetOptions, images: int) -> dict[str, Any]:
    return {"trial": spec.trial, "seed": seed, **options.record(), "dataset_images": images,
            "object": f"g{spec.group:03d}", "outcome": "error", "reason": reason, "positives": 0, "negatives": 0,
            "wall_time_s": 0.0}


# ----------------------------------------------------------------------------------- simulated grasp check
GANTRY = "gantry"
FINGERS = (f"{GANTRY}_gripper_l_finger_joint", f"{GANTRY}_gripper_r_finger_joint")
AXES = ("x", "y", "z", "yaw")
PALM_TO_FINGERTIP = ARM5_GRIPPER["finger_x1"]  # m from the palm frame (x down) to the fingertips


def gantry() -> Model:
    """The arm5's gripper (:data:`ARM5_GRIPPER`) on a gantry: prismatic x, y, z and a revolute yaw from ``base``
    (welded at the bench top) to the palm, whose approach axis points down; q = (x, y, z, yaw) puts the palm frame
    there, its closing direction at yaw + 90 deg from x."""
    m = Model(GANTRY, links=[Link("base", 0.05)],
              comment="Test rig: the arm5 gripper on an x-y-z-yaw gantry, palm facing down.")
    parent = "base"
    for link, joint, kind, axis, limits in (("carriage_x", "x", "prismatic", (1, 0, 0), (-0.5, 0.5)),
                                            ("carriage_y", "y", "prismatic", (0, 1, 0), (-0.5, 0.5)),
                                            ("lift", "z", "prismatic", (0, 0, 1), (0.0, 0.5)),
                                            ("wrist", "yaw", "revolute", (0, 0, 1), (-np.pi, np.pi))):
        m.links.append(Link(link, 0.05, relative_to=parent))
        m.joints.append(Joint(joint, kind, parent, link, axis, *limits, velocity=1.0, effort=50.0))
        parent = link
    add_gripper(m, "wrist", (0.0, 0.0, 0.0, 0.0, np.pi / 2, 0.0), GripperSpec(prefix=GANTRY, **ARM5_GRIPPER))
    return m


@dataclass
class CheckRig:
    station: Station
    simulator: Simulator


def mat() -> Model:
    """A rubber mat over the presented area, its top face its link's origin: objects rest on it with a contact
    patch (on the bench's own top, point contact lets a light flat object sink millimetres in a second)."""
    shape = Shape("mat", Box(MAT), (0.0, 0.0, -MAT[2] / 2, 0.0, 0.0, 0.0), (0.3, 0.3, 0.3, 1.0), friction=FRICTION,
                  hydroelastic=Hydroelastic(modulus=1e7, dissipation=5.0))
    return Model("mat", links=[Link("mat", 1.0, [shape])], comment="Test rig: a rubber mat, top face at the origin.")


@lru_cache(maxsize=1)
def _check_rig(shapes: tuple[ShapeSpec, ...]) -> CheckRig:
    """The bench with a rubber mat on it, the gantry gripper and ``shapes``; once a batch a process (reset for
    each check). The objects touch the mat, not the bench."""
    scenario = load_scenario(SCENARIO)
    scenario.directives = [d for d in scenario.directives if (d.add_model is not None and d.add_model.name == "bench")
                           or (d.add_weld is not None and d.add_weld.child.startswith("bench::"))]
    for name, model in ((GANTRY, gantry()), ("mat", mat())):
        path = Path(_sdf_folder().name) / f"{name}.sdf"
        atomic_write_text(path, model.xml())
        scenario.directives += [ModelDirective(add_model=AddModel(name=name, file=f"file://{path}")),
                                ModelDirective(add_weld=AddWeld(parent="bench::top", child=f"{name}::{model.links[0].name}"))]
    scenario = _add_shapes(scenario, shapes)
    scenario.cameras = {}
    scenario.plant_config.time_step = CHECK_STEP
    scenario.robots = {GANTRY: RobotDriver(model=GANTRY, kp=2000.0, kd=60.0, gains={"yaw": [20.0, 1.0]},
                                           grippers={"gripper": GripperDriver(joints=list(FINGERS), kp=300.0, kd=5.0)})}
    station = build_station(scenario, source="the simulated grasp check")
    plant = station.plant
    bench = plant.GetBodyByName("base", plant.GetModelInstanceByName("bench"))
    objects = [g for s in shapes for g in plant.GetCollisionGeometriesForBody(
        plant.GetBodyByName("body", plant.GetModelInstanceByName(s.name)))]
    station.scene_graph.collision_filter_manager().Apply(CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet(plant.GetCollisionGeometriesForBody(bench)), GeometrySet(objects)))
    return CheckRig(station, Simulator(station.diagram))


def simulated_grasp(shapes: tuple[ShapeSpec, ...], poses: dict[str, RigidTransform], grasp: Grasp) -> bool:
    """Try ``grasp`` in Drake: the gripper, open to the grasp's opening and turned to its angle, comes down over
    its centre until the fingertips are 3 mm above the bench, closes, and lifts 5 cm; held when the object rose
    with it."""
    rig = _check_rig(shapes)
    station, simulator = rig.station, rig.simulator
    context = simulator.get_mutable_context()
    context.SetTime(0.0)
    station.place_objects(context, tuple(shape.name for shape in shapes), poses)
    plant, plant_context = station.plant, station.plant_context(context)
    x, y = grasp.centre  # the gantry stands at the bench top: its x and y are T's
    yaw = fold_angle(grasp.angle - np.pi / 2)  # the closing direction is the wrist's y
    above = grasp.height + 0.015 + PALM_TO_FINGERTIP
    down = ARM5.fingertip_height + PALM_TO_FINGERTIP
    opening = float(np.clip(grasp.opening, ARM5.min_opening, ARM5.max_opening))
    model = plant.GetModelInstanceByName(GANTRY)
    q, v = plant.GetPositions(plant_context), plant.GetVelocities(plant_context)
    for name, value in zip((*AXES, *FINGERS), (x, y, above, yaw, -opening / 2, opening / 2)):
        joint = plant.GetJointByName(name, model)
        q[joint.position_start()], v[joint.velocity_start()] = value, 0.0
    plant.SetPositions(plant_context, q)
    plant.SetVelocities(plant_context, v)
    position = station.diagram.GetInputPort(f"{GANTRY}.position_command")
    width = station.diagram.GetInputPort(f"{GANTRY}.gripper_opening_command")
    body = plant.GetBodyByName("body", plant.GetModelInstanceByName(grasp.object))
    z0 = body.EvalPoseInWorld(plant_context).translation()[2]
    station.initialize(context)  # the commands this check does not drive (velocity, acceleration) at rest
    width.FixValue(context, [opening])
    position.FixValue(context, [x, y, above, yaw])
    simulator.Initialize()

    def move(z_from: float, z_to: float, duration: float, steps: int = 8) -> None:
        for k in range(1, steps + 1):
            position.FixValue(context, [x, y, z_from + (z_to - z_from) * k / steps, yaw])
            simulator.AdvanceTo(context.get_time() + duration / steps)

    move(above, down, 0.2)
    width.FixValue(context, [0.0])
    simulator.AdvanceTo(context.get_time() + 0.25)
    move(down, down + LIFT, 0.25)
    simulator.AdvanceTo(context.get_time() + 0.15)
    return bool(body.EvalPoseInWorld(plant_context).translation()[2] - z0 > HELD * LIFT)


# ---------------------------------------------------------------------------------------------- the dataset
def _stats(values: list[int]) -> dict[str, float]:
    return {"mean": round(float(np.mean(values)), 2), "min": int(min(values)), "max": int(max(values))} if values \
        else {"mean": 0.0, "min": 0, "max": 0}


def _agreement(checks: list[dict[str, Any]]) -> dict[str, Any]:
    def share(rows: list[dict[str, Any]]) -> float | None:
        return round(sum(r["agree"] for r in rows) / len(rows), 3) if rows else None

    positives = [c for c in checks if c["label"]]
    negatives = [c for c in checks if not c["label"]]
    return {"grasps": len(checks), "agreement": share(checks),
            "positives": {"checked": len(positives), "held": sum(c["held"] for c in positives),
                          "agreement": share(positives)},
            "negatives": {"checked": len(negatives), "held": sum(c["held"] for c in negatives),
                          "agreement": share(negatives)},
            "by_reason": {reason: {"checked": len(rows), "held": sum(c["held"] for c in rows)}
                          for reason in ("antipodal", *REASONS)
                          for rows in [[c for c in checks if c["reason"] == reason]] if rows}}


def run_dataset(out: Path, seed: int, *, workers: int = 1, backend: str = "local", resume: bool = False,
                limit: int | None = None, objects: int = DEFAULT_COUNT, families: Sequence[str] = FAMILIES,
                paper_objects: bool = True, camera: DatasetCamera | None = None, check_every: int = CHECK_EVERY,
                fit_dictionary: bool = False) -> tuple[dict[str, Any], str]:
    """Render and label the dataset (``limit`` images, default 3 a shape; ``objects`` generated shapes of
    ``families`` plus, with ``paper_objects``, the paper's five; through ``camera``, default the bench's) through
    the campaign runner (the first image writes ``camera.yaml``: the camera's intrinsics and pose, as any
    Cornell-format folder may carry them), then write ``z.txt`` and ``shapes.json``."""
    from drake_grasp.campaigns.campaign import run_campaign

    if fit_dictionary:
        raise UserError("--fit-dictionary: pose-class only (grasp-rectangle labels need no colour dictionary)")
    if objects < 1:
        raise UserError(f"--objects must be at least 1 (got {objects})")
    if limit is not None and limit < 1:
        raise UserError(f"--images must be at least 1 (got {limit})")
    if check_every < 1:
        raise UserError(f"check_every must be at least 1 (got {check_every})")
    options = DatasetOptions(objects, tuple(families), paper_objects, camera)
    shapes = _shapes(seed, options)  # checks the families
    specs = design(seed, options, limit, check_every)
    images = len(specs)
    records = run_campaign(partial(image_task, seed=seed, options=options, images=images, folder=str(out)), specs,
                           out, partial(failed_image, seed=seed, options=options, images=images), workers=workers,
                           backend=backend, resume=resume,
                           expect={"seed": seed, **options.record(), "dataset_images": images},
                           desc="images")
    labelled = [r for r in records if r["outcome"] == "labelled"]
    atomic_write_text(out / "z.txt", "".join(f"{r['image']} {r['object']} {'+'.join(r['objects'])}\n"
                                             for r in labelled))
    group_of = {k: g for g, members in enumerate(groups(options)) for k in members}
    write_json(out / "shapes.json", [{"name": s.name, "family": s.family, "group": f"g{group_of[k]:03d}",
                                      "mass_kg": None if s.file else s.mass, "file": s.file} for k, s in enumerate(shapes)])
    checks = [c for r in records for c in r.get("checks", [])]
    reasons = Counter()
    for r in labelled:
        reasons.update(r["negative_reasons"])
    fields = {
        "images": len(labelled), "design_images": images, "objects": len(shapes), "generated_objects": objects,
        "families": list(options.families), "paper_objects": paper_objects,
        "camera": None if camera is None else camera.as_dict(),
        "object_ids": len({r["object"] for r in labelled}),
        "outcomes": dict(Counter(r["outcome"] for r in records)),
        "scenes_by_object_count": {str(n): c for n, c in sorted(Counter(len(r["objects"]) for r in labelled).items())},
        "positives_per_image": _stats([r["positives"] for r in labelled]),
        "negatives_per_image": _stats([r["negatives"] for r in labelled]),
        "negative_reasons": dict(reasons.most_common()),
        "sim_check": {"images": sum(1 for r in records if r.get("checks")), **_agreement(checks)},
        "timing_s": {"image_wall_median": median([r.get("wall_time_s") for r in records]),
                     "render_median": median([r["timing_s"]["render"] for r in labelled]),
                     "label_median": median([r["timing_s"]["label"] for r in labelled]),
                     "check_median": median([r["timing_s"]["check"] for r in labelled if r.get("checks")])},
        "gripper": {"min_opening_m": ARM5.min_opening, "max_opening_m": ARM5.max_opening, "jaw_m": ARM5.jaw,
                    "friction": round(ARM5.friction, 4)},
    }
    check = fields["sim_check"]
    made = f"{objects} procedural shapes of {', '.join(options.families)}" + (
        " and the paper's five" if paper_objects else "")
    body = (f"grasp-rectangle dataset: {len(labelled)} Cornell-format images ({images} designed; "
            f"{fields['outcomes']}) of {len(shapes)} objects ({made}) through "
            f"{'the bench camera' if camera is None else camera.as_dict()} in "
            f"{fields['object_ids']} object ids (`z.txt`), scenes by object count "
            f"{fields['scenes_by_object_count']}.\n\n"
            f"Positives an image {fields['positives_per_image']}, negatives {fields['negatives_per_image']}; "
            f"negative reasons {fields['negative_reasons']}.\n\n"
            f"Simulated grasp check: {check['grasps']} labels on {check['images']} images, agreement "
            f"{check['agreement']} (positives held {check['positives']['held']}/{check['positives']['checked']}, "
            f"negatives held {check['negatives']['held']}/{check['negatives']['checked']}).\n\n"
            + markdown_table(["label reason", "checked", "held"],
                             [[k, v["checked"], v["held"]] for k, v in check["by_reason"].items()])
            + f"\nTiming (s, median an image): {fields['timing_s']}.\n")
    return fields, body
