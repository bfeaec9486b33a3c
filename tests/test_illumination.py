"""Illuminations: a camera's copies under other lights; a colour dictionary fitted under the training lights
finds the object under the test lights."""

import numpy as np
import pytest

from drake_grasp.errors import UserError
from drake_grasp.perception.segmentation import ColourDictionary, grey_world, segment
from drake_grasp.scenarios.illumination import TEST, TRAINING, illuminated, with_illuminations
from drake_grasp.scenarios.scenario import load_scenario
from drake_grasp.scenarios.station import build_station


@pytest.fixture(scope="module")
def lit():
    station = build_station(with_illuminations(load_scenario("lwa4d_table"), "workspace"))
    context = station.diagram.CreateDefaultContext()
    label = station.render("workspace", context, ("label",))["label"]
    box = int(station.plant.GetBodyByName("body", station.plant.GetModelInstanceByName("box")).index())
    images = {name: station.render(illuminated("workspace", name), context, ("rgb",))["rgb"]
              for name in [*TRAINING, *TEST]}
    return images, label == box


def test_there_are_five_training_and_three_other_test_lights(lit):
    images, _ = lit
    assert len(TRAINING) >= 5 and len(TEST) >= 3 and not set(TRAINING) & set(TEST)
    means = np.array([image.reshape(-1, 3).mean(axis=0) for image in images.values()])
    assert np.ptp(means.sum(axis=1)) > 100  # intensity varies
    tint = means[:, 0] / means[:, 2]
    assert np.ptp(tint) > 0.2  # and colour temperature


def test_a_dictionary_fitted_under_training_lights_finds_the_box_under_test_lights(lit):
    raw, box = lit
    images = {name: grey_world(image) for name, image in raw.items()}
    ys, xs = np.nonzero(box)
    window = (slice(ys.min(), ys.max() + 1), slice(xs.min(), xs.max() + 1))
    objects = [images[name][window] for name in TRAINING]
    background = [np.where(box[..., None], 0, images[name])[:240, :320] for name in TRAINING]
    background += [images[name][-200:, -300:] for name in TRAINING]
    dictionary = ColourDictionary.fit(objects, background, seed=0, white_balance=True)
    for name in TEST:
        segments = segment(raw[name], dictionary)  # the dictionary balances the frame itself
        assert segments, name
        u, v = segments[0].centroid_uv
        assert box[int(round(v)), int(round(u))], name  # the largest segment is on the box


def test_unknown_names_are_refused():
    with pytest.raises(UserError, match="no camera 'nope'"):
        with_illuminations(load_scenario("lwa4d_table"), "nope")
    with pytest.raises(UserError, match="unknown illumination 'disco'"):
        with_illuminations(load_scenario("lwa4d_table"), "workspace", ["disco"])


LIGHT_SET = """
dim_blue_spot:
- {type: spot, frame: world, intensity: 0.5, position: [0.1, 0.3, 1.9], direction: [0.0, -0.2, -1.0],
   cone_angle: 45, attenuation_values: [1, 0, 0], color: {rgba: [0.7, 0.8, 1.0, 1.0]}}
warm_point:
- {type: point, frame: world, intensity: 1.0, position: [0.6, 0.6, 1.6], attenuation_values: [1, 0, 0],
   color: {rgba: [1.0, 0.75, 0.55, 1.0]}}
"""


def test_a_users_light_set_lights_the_camera_by_value(tmp_path):
    """read_light_set checks each light and gives its YAML text; a station lit by it renders differently
    from the shipped lights, the same for the same text (it travels with a trial's spec to any worker)."""
    from drake_grasp.pipelines.pose_class.trial import pose_class_station
    from drake_grasp.scenarios.illumination import lights_of, read_light_set

    path = tmp_path / "lights.yaml"
    path.write_text(LIGHT_SET)
    lights = read_light_set(path)
    assert list(lights) == ["dim_blue_spot", "warm_point"]
    assert lights_of("warm_point", lights["warm_point"])[0].type == "point"
    frames = {}
    for name, text in [("warm_point", lights["warm_point"]), ("dim_blue_spot", lights["dim_blue_spot"]),
                       ("mixed", "")]:
        station = pose_class_station(name, lights=text)
        frames[name] = station.render("workspace", station.diagram.CreateDefaultContext(), ("rgb",))["rgb"][..., :3]
    means = {name: frame.reshape(-1, 3).mean(axis=0) for name, frame in frames.items()}
    assert means["warm_point"][0] / means["warm_point"][2] > means["dim_blue_spot"][0] / means["dim_blue_spot"][2] + 0.1
    assert np.abs(frames["warm_point"].astype(int) - frames["mixed"]).mean() > 5


@pytest.mark.parametrize("text, expected", [
    ("[1, 2]", "maps each light's name"),
    ("overhead: [{type: directional}]", "training light's name"),
    ("a: []", "non-empty list"),
    ("a: [{type: laser}]", "field 'type' must be one of"),
    ("a: [{type: point, frame: table}]", "field 'frame'"),
    ("a: [{type: point, glow: 2}]", "glow"),
    ("a: [{type: point, intensity: -1}]", "field 'intensity'"),
    ("a: [{type: point", "malformed YAML"),
])
def test_a_bad_light_set_is_one_line_naming_the_file_and_light(tmp_path, text, expected):
    from drake_grasp.scenarios.illumination import read_light_set

    path = tmp_path / "lights.yaml"
    path.write_text(text)
    with pytest.raises(UserError, match=expected) as error:
        read_light_set(path)
    assert str(path) in str(error.value) and "\n" not in str(error.value)


def test_the_test_lights_replace_the_three_in_both_designs(tmp_path):
    from drake_grasp.pipelines.pose_class import database
    from drake_grasp.pipelines.pose_class.experiment import paper_design
    from drake_grasp.scenarios.illumination import read_light_set

    path = tmp_path / "lights.yaml"
    path.write_text(LIGHT_SET)
    lights = read_light_set(path)
    trials = paper_design(lights)
    assert {s.illumination for s in trials} == set(lights) and all(s.lights == lights[s.illumination] for s in trials)
    images = database.design(lights)
    assert {s.illumination for s in images if s.split == "test1"} == set(lights)
    assert {s.illumination for s in images if s.split == "train"} == set(TRAINING)
    assert len(images) == len(database.design()) - 44 * 15 * (len(TEST) - len(lights))


def test_generated_lamps_are_spots_and_bulbs_of_their_own_drawn_from_the_seed():
    """A colour dictionary's extra lamps: valid Drake lights, spots and bare bulbs in turn, each with a fill, the
    same for the same generator and others for another; none is a shipped light."""
    from drake_grasp.pipelines.pose_class.database import generated_lights
    from drake_grasp.scenarios.illumination import ILLUMINATIONS, lights_of

    lamps = generated_lights(np.random.default_rng(3), 4)
    assert list(lamps) == ["lamp0", "lamp1", "lamp2", "lamp3"] and not set(lamps) & set(ILLUMINATIONS)
    parsed = [lights_of(name, text) for name, text in lamps.items()]
    assert [[light.type for light in lights] for lights in parsed] == [["spot", "directional"],
                                                                       ["point", "directional"]] * 2
    assert all(1.3 <= lights[0].position[2] <= 2.2 and 0.6 <= lights[0].intensity <= 1.3 for lights in parsed)
    assert generated_lights(np.random.default_rng(3), 4) == lamps
    assert generated_lights(np.random.default_rng(4), 4) != lamps
