"""Colour-dictionary segmentation (pose-class's Algorithm 1) on synthetic images."""

import time

import numpy as np
import pytest

from drake_grasp.errors import UserError
from drake_grasp.perception.segmentation import ColourDictionary, segment

WOOD, GREY = (110, 75, 40), (90, 90, 95)  # table and floor
RED, BLUE = (200, 30, 30), (30, 60, 200)  # two objects


def _noisy(shape, colour, rng, sigma=6.0):
    return np.clip(rng.normal(colour, sigma, (*shape, 3)), 0, 255).astype(np.uint8)


@pytest.fixture(scope="module")
def dictionary():
    rng = np.random.default_rng(0)
    objects = [_noisy((100, 100), c, rng) for c in (RED, BLUE) for _ in range(3)]
    background = [_noisy((100, 100), c, rng) for c in (WOOD, GREY) for _ in range(3)]
    return ColourDictionary.fit(objects, background, m=8, seed=1)


def test_key_features_are_the_centres_only_objects_hit(dictionary):
    for colour, expected in ((RED, True), (BLUE, True), (WOOD, False), (GREY, False)):
        nearest = np.argmin(np.linalg.norm(dictionary.centres - np.array(colour, np.float32), axis=1))
        assert dictionary.key[nearest] == expected, colour
    assert np.all(dictionary.background_hits[dictionary.key] < 0.01 * dictionary.object_hits[dictionary.key])


def test_a_scene_of_two_objects_gives_two_crops_where_they_are(dictionary):
    rng = np.random.default_rng(3)
    frame = _noisy((480, 640), WOOD, rng)
    frame[:120] = _noisy((120, 640), GREY, rng)
    frame[200:260, 100:220] = _noisy((60, 120), RED, rng)  # a box
    frame[300:420, 400:430] = _noisy((120, 30), BLUE, rng)  # a pen
    start = time.perf_counter()
    segments = segment(frame, dictionary)
    assert time.perf_counter() - start < 1.0  # a look-up per pixel (the benchmark times it properly)
    assert len(segments) == 2
    boxes = sorted(s.box for s in segments)
    assert boxes[0][:2] == (100, 200) and boxes[0][2:] == (120, 60)
    assert boxes[1][:2] == (400, 300) and boxes[1][2:] == (30, 120)
    pen = next(s for s in segments if s.box[0] == 400)
    assert pen.centroid_uv == pytest.approx((414.5, 359.5), abs=0.5)
    assert pen.column_projection.shape == (30,) and pen.row_projection.sum() == pen.pixels


def test_the_dictionary_saves_as_arrays_only(dictionary, tmp_path):
    path = dictionary.save(tmp_path / "dictionary.npz")
    loaded = ColourDictionary.load(path)
    assert np.array_equal(loaded.centres, dictionary.centres) and np.array_equal(loaded.key, dictionary.key)
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(UserError, match="bad.npz"):
        ColourDictionary.load(tmp_path / "bad.npz")


def test_the_pose_class_benchmark_segments_the_rendered_box():
    from drake_grasp.commands.bench import pose_class_rows

    row = pose_class_rows(repeats=3)
    assert row["segments_found"] == 1  # the station's box, from a dictionary fitted on its own crops
    assert set(row) >= {"mpcnn_ms_per_crop_one_thread", "segmentation_ms_per_frame", "kmeans_ms_per_frame"}
