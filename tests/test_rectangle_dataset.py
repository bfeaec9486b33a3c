"""The grasp-rectangle dataset: procedural shapes, labels from geometry on hand-made cases, the design's object
ids, and a tiny dataset end to end (Cornell folder, object ids, resume)."""

import json
from collections import Counter

import numpy as np
import pytest
import shapely
from pydrake.math import RigidTransform, RollPitchYaw
from shapely.geometry import Polygon

from drake_grasp.assets.shapes import DEFAULT_COUNT, FAMILIES, MAX_MASS, dataset_shapes, generate
from drake_grasp.cli.main import main
from drake_grasp.errors import UserError
from drake_grasp.grasping.rectangle_labels import (
    ARM5,
    Item,
    Solid,
    evaluate,
    footprint,
    label_item,
    rest_height,
    to_rectangle,
)
from drake_grasp.learning.data.cornell import find_cornell
from drake_grasp.perception.camera import CameraModel
from drake_grasp.pipelines.grasp_rectangle.dataset import (
    DatasetCamera,
    DatasetOptions,
    cloth_colour,
    design,
    groups,
    run_dataset,
)


def test_shapes_are_a_pure_function_of_seed_and_index_and_distinct():
    shapes = dataset_shapes(3, extra=("marker", "tape_roll"))
    generated = shapes[:DEFAULT_COUNT]
    assert len(generated) == DEFAULT_COUNT >= 200 and [s.name for s in shapes[DEFAULT_COUNT:]] == ["marker", "tape_roll"]
    assert shapes[-1].file == "package://drake_grasp/objects/tape_roll.sdf"
    assert len({s.sdf() for s in generated}) == DEFAULT_COUNT and len({s.name for s in shapes}) == len(shapes)
    assert Counter(s.family for s in generated) == {f: DEFAULT_COUNT // len(FAMILIES) for f in FAMILIES}
    assert all(0 < s.mass <= MAX_MASS for s in generated)
    generate.cache_clear()
    assert [generate(3, k).sdf() for k in range(DEFAULT_COUNT)] == [s.sdf() for s in generated]
    assert generate(4, 0).sdf() != generated[0].sdf()


def test_every_family_loads_in_drake_resting_on_the_bench_top():
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from drake_grasp.grasping.rectangle_labels import body_solids, support

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(), builder)
    shapes = [generate(5, k) for k in range(len(FAMILIES))]
    for shape in shapes:
        Parser(plant).AddModelsFromString(shape.sdf(), "sdf")
    plant.Finalize()
    for shape in shapes:
        body = plant.GetBodyByName("body", plant.GetModelInstanceByName(shape.name))
        solids = body_solids(plant, scene_graph.model_inspector(), body)
        assert len(solids) == len(shape.parts)
        # Generated shapes rest as built: their lowest point at the body origin's height.
        assert rest_height(solids, RigidTransform()) == pytest.approx(0.0, abs=1e-9), shape.family
        assert 0.004 < support(solids, RigidTransform(), np.array([0.0, 0.0, 1.0])) < 0.045, shape.family
        assert footprint(solids, RigidTransform()).area > 0


def test_rest_height_and_footprint_of_a_lying_cylinder():
    cylinder = [Solid("cylinder", (0.01, 0.08), RigidTransform())]
    R = RollPitchYaw(0.0, np.pi / 2, 0.0)
    assert rest_height(cylinder, RigidTransform(R, [0, 0, 0])) == pytest.approx(0.01)
    x0, y0, x1, y1 = footprint(cylinder, RigidTransform(R, [0.1, 0.0, 0.0])).bounds
    assert (x0, x1, y1 - y0) == pytest.approx((0.06, 0.14, 0.02), abs=1e-4)


BAR = Item("bar", shapely.box(-0.03, -0.01, 0.03, 0.01), height=0.02, com=(0.0, 0.0))  # 60 x 20 mm, 20 mm tall


def test_a_grasp_across_a_20mm_bar_holds_and_one_along_its_60mm_length_does_not():
    across = evaluate(BAR, [], (0.0, 0.0), np.pi / 2)
    assert across.positive and across.opening == pytest.approx(0.02 + 2 * ARM5.clearance)
    assert across.centre == pytest.approx((0.0, 0.0))
    along = evaluate(BAR, [], (0.0, 0.0), 0.0)
    assert along.reason == "too wide" and along.opening == pytest.approx(ARM5.max_opening)
    # Off its centre the chord's midpoint is still the bar's middle line.
    assert evaluate(BAR, [], (0.01, 0.005), np.pi / 2).centre == pytest.approx((0.01, 0.0))
    assert evaluate(BAR, [], (0.0, 0.03), np.pi / 2).reason == "off the object"
    rod = Item("rod", shapely.box(-0.03, -0.004, 0.03, 0.004), 0.02, (0, 0))  # 8 mm: less than the gripper closes
    assert evaluate(rod, [], (0, 0), np.pi / 2).reason == "too thin"
    assert evaluate(rod, [], (0, 0), np.pi / 2 - 0.8).reason == "too thin"  # 11 mm across, but it turns to 8
    assert evaluate(Item("card", BAR.footprint, 0.004, (0, 0)), [], (0, 0), np.pi / 2).reason == "too flat"


def test_a_neighbour_under_a_finger_or_between_the_jaws_makes_a_grasp_negative():
    # The fingers come down at y = +-(10 + 2) mm to +-18 mm, 16 mm wide across x.
    under = Item("under", shapely.box(-0.005, 0.016, 0.005, 0.03), 0.02, (0.0, 0.023))
    assert evaluate(BAR, [under], (0.0, 0.0), np.pi / 2).reason == "on a neighbour"
    aside = Item("aside", shapely.box(0.015, 0.016, 0.03, 0.03), 0.02, (0.02, 0.023))  # beyond the jaw's 8 mm
    assert evaluate(BAR, [aside], (0.0, 0.0), np.pi / 2).positive


def _wedge(half_angle_deg: float, height: float) -> Item:
    """A wedge pointing along -y whose sides turn ``half_angle_deg`` from the closing direction x."""
    half_width = height / np.tan(np.radians(90 - half_angle_deg))
    return Item("wedge", Polygon([(0, 0), (half_width, height), (-half_width, height)]), 0.02, (0.0, height / 2))


def test_contacts_must_lie_in_the_friction_cone():
    assert np.degrees(ARM5.cone) == pytest.approx(47.49, abs=0.01)  # mu 1.09: pads 1.2 on objects 1.0
    # The fingers first touch the wedge's sides at the top edge of their band: its normals turn the wedge's angle
    # from the closing direction there.
    steep, gentle = _wedge(55.0, 0.02), _wedge(20.0, 0.05)
    assert evaluate(steep, [], (0.0, 0.005), 0.0).reason == "friction"
    assert evaluate(gentle, [], (0.0, 0.03), 0.0).positive
    slippery = ARM5.__class__(**{**ARM5.__dict__, "friction": 0.3})
    assert evaluate(gentle, [], (0.0, 0.03), 0.0, slippery).reason == "friction"
    # A round thing is taken at its tangent points, square to the fingers, or near them: 13 mm off a 15 mm disc's
    # centre the band still reaches within 5 mm of it, where the rim turns asin(5/15) = 19 deg.
    disc = Item("disc", shapely.Point(0, 0).buffer(0.015, quad_segs=16), 0.02, (0.0, 0.0))
    assert evaluate(disc, [], (0.0, 0.006), 0.0).positive and evaluate(disc, [], (0.0, 0.013), 0.0).positive
    # A 12 mm bar taken 50 deg aslant (37 mm across the band): the fingers' corners meet its faces 50 deg off.
    bar = Item("bar", shapely.box(-0.03, -0.006, 0.03, 0.006), 0.02, (0.0, 0.0))
    assert evaluate(bar, [], (0.0, 0.0), np.radians(90 - 50)).reason == "friction"
    assert evaluate(bar, [], (0.0, 0.0), np.radians(90 - 40)).positive


def test_labels_of_an_object_are_spread_positives_and_near_misses_that_match_none():
    from drake_grasp.perception.rectangles import matches

    grasps = label_item(BAR, [], np.random.default_rng(0))
    positives, negatives = [g for g in grasps if g.positive], [g for g in grasps if not g.positive]
    assert 3 <= len(positives) <= 6 and 2 <= len(negatives) <= 4
    assert all(np.cos(p.angle) ** 2 < 0.5 for p in positives)  # across the bar, within 45 deg
    assert not any(matches(n.metric(), p.metric()) for n in negatives for p in positives)


def test_a_rectangle_projects_with_the_camera_at_the_objects_top():
    # A camera 1 m above T's origin looking down, image x along T's x.
    camera = CameraModel(640, 480, 500.0, 500.0, 319.5, 239.5, X_WC=RigidTransform(RollPitchYaw(np.pi, 0, 0),
                                                                                     [0, 0, 1.0]))
    grasp = evaluate(BAR, [], (0.0, 0.0), np.pi / 2)
    rectangle = to_rectangle(grasp, camera, RigidTransform())
    depth = 1.0 - BAR.height
    assert (rectangle.x, rectangle.y) == pytest.approx((319.5, 239.5))
    assert rectangle.opening == pytest.approx(500.0 * grasp.opening / depth)
    assert rectangle.jaw == pytest.approx(500.0 * ARM5.jaw / depth)
    assert abs(rectangle.theta) == pytest.approx(np.pi / 2)


def test_scenes_draw_their_objects_from_one_group():
    specs = design(3)
    by_group = groups(DatasetOptions())
    assert len(specs) == 3 * (DEFAULT_COUNT + 5) and [s.trial for s in specs] == list(range(len(specs)))
    assert sorted(k for g in by_group for k in g) == list(range(DEFAULT_COUNT + 5))
    assert all(set(s.shapes) == set(by_group[s.group]) and 1 <= s.count <= 4 for s in specs)
    single = sum(s.count == 1 for s in specs) / len(specs)
    assert 0.5 < single < 0.7
    assert design(3) == specs and design(3, images=10) == design(3, images=10)
    training = DatasetOptions(families=("box", "ring"), paper_objects=False)  # no group of the paper's five
    assert sorted(k for g in groups(training) for k in g) == list(range(DEFAULT_COUNT))


def test_a_training_set_leaves_out_families_and_the_paper_objects():
    shapes = dataset_shapes(4, 30, (), ("box", "ring"))
    assert len(shapes) == 30 and {s.family for s in shapes} == {"box", "ring"}
    assert shapes[0] == generate(4, 0) and shapes[1] == generate(4, 8)  # the same shapes as in a full set
    with pytest.raises(UserError, match="unknown shape family 'sphere'"):
        dataset_shapes(4, 3, (), ("box", "sphere"))
    colours = [cloth_colour(2, b) for b in range(60)]
    assert 10 < sum(c is None for c in colours) < 30 and len({c for c in colours if c}) > 30  # bare or any colour


def test_a_dataset_camera_looks_at_the_presented_area_from_its_height():
    from drake_grasp.pipelines.grasp_rectangle.trial import CAMERA, SCENARIO, WORKSPACE_B
    from drake_grasp.scenarios.scenario import load_scenario

    config = DatasetCamera(0.8, 500.0, 20.0).configure(load_scenario(SCENARIO).cameras[CAMERA])
    X_TC = config.X_PB.GetDeterministicValue()
    assert config.X_PB.base_frame == "bench::top" and X_TC.translation()[2] == pytest.approx(0.8)
    axis = X_TC.rotation().col(2)  # the optical axis meets the bench at the area's centre
    p = X_TC.translation() + axis * (-X_TC.translation()[2] / axis[2])
    assert p[:2] == pytest.approx(np.mean(WORKSPACE_B, axis=1), abs=1e-9)
    assert np.degrees(np.arccos(-axis[2])) == pytest.approx(20.0)
    assert config.focal_x() == 500.0
    for bad, field in (((0.2, 500.0), "--camera-height"), ((1.0, 50.0), "--focal"), ((1.0, 500.0, 60.0), "--tilt")):
        with pytest.raises(UserError, match=field):
            DatasetCamera(*bad)


def test_bad_options_are_user_errors(tmp_path):
    with pytest.raises(UserError, match="--objects"):
        run_dataset(tmp_path, 1, objects=0)
    with pytest.raises(UserError, match="--images"):
        run_dataset(tmp_path, 1, limit=0)
    assert main(["dataset", "grasp-rectangle", "--fit-dictionary", "--out", str(tmp_path)]) == 2
    assert main(["dataset", "grasp-rectangle", "--camera-height", "1.0", "--out", str(tmp_path)]) == 2
    assert main(["dataset", "pose-class", "--no-paper-objects", "--out", str(tmp_path)]) == 2


def test_a_tiny_dataset_is_a_cornell_folder_with_object_ids_and_resumes(tmp_path):
    out = tmp_path / "data"
    argv = ["dataset", "grasp-rectangle", "--seed", "5", "--objects", "6", "--images", "3", "--out", str(out)]
    assert main(argv) == 0
    images = find_cornell(out)
    assert [im.number for im in images] == [100, 101, 102]
    assert all(im.positives and im.object_id and im.depth_path for im in images)
    assert {im.object_id for im in images} <= {"g000", "g001", "g002"}
    assert images[0].focal_px == pytest.approx(577.3)  # the folder's camera.yaml: the bench's camera
    report = json.loads((out / "report.json").read_text())
    assert report["images"] == 3 and report["objects"] == 11 and report["positives_per_image"]["min"] >= 1
    assert report["sim_check"]["images"] == 1 and report["sim_check"]["grasps"] >= 2
    records = (out / "trials.jsonl").read_text()
    assert main([*argv, "--resume"]) == 0
    assert (out / "trials.jsonl").read_text() == records  # nothing redone
