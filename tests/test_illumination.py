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
