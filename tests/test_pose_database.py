"""pose-class's database: the design's counts, and a few images rendered, segmented and cropped end to end."""

import json
from collections import Counter

import cv2
import numpy as np

from drake_grasp.cli.main import main
from drake_grasp.perception.segmentation import ColourDictionary
from drake_grasp.pipelines.pose_class.database import DICTIONARY_CENTRES, SHIPPED_DICTIONARY, design


def test_the_design_counts_are_the_papers():
    specs = design()
    counts = Counter(s.split for s in specs)
    assert counts == {"train": 1320, "test1": 1980} and sum(s.central for s in specs) == 924
    per_class = Counter((s.split, s.pose_class) for s in specs)
    assert set(per_class.values()) == {30, 45}
    assert len({s.illumination for s in specs if s.split == "train"} & {s.illumination for s in specs
                                                                         if s.split == "test1"}) == 0


def test_a_few_images_become_crops_from_the_segmentation(tmp_path):
    out = tmp_path / "db"
    assert main(["dataset", "pose-class", "--seed", "5", "--images", "10", "--out", str(out)]) == 0
    records = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    assert len(records) == 10 and {"object", "class", "yaw_deg", "illumination", "seed", "split"} <= set(records[0])
    crops = [r for r in records if r["outcome"] == "crop"]
    assert len(crops) >= 8
    image = cv2.imread(str(out / crops[0]["crop"]), cv2.IMREAD_GRAYSCALE)
    assert image.shape == (46, 46)
    report = json.loads((out / "report.json").read_text())
    assert report["images"] == 10 and (out / "dictionary.npz").is_file() and (out / "calibration/camera.yaml").is_file()
    # The crops rest on the table the seed's own calibration measured, and the report says how near the truth.
    assert abs(report["table_height_error_mm"]) < 1.0 and report["camera_error"]["translation_mm"] < 10.0
    assert report["lights"]["test1"] == sorted({r["illumination"] for r in records if r["split"] == "test1"})
    assert main(["dataset", "pose-class", "--seed", "5", "--images", "10", "--out", str(out), "--resume"]) == 0
    assert len((out / "trials.jsonl").read_text().splitlines()) == 10  # nothing redone
    # The segmentation's dictionary is the shipped one, fitted once, as the live pipeline's.
    shipped, copied = ColourDictionary.load(SHIPPED_DICTIONARY), ColourDictionary.load(out / "dictionary.npz")
    assert not report["dictionary_fitted"]
    np.testing.assert_array_equal(copied.centres, shipped.centres)
    np.testing.assert_array_equal(copied.key, shipped.key)


def test_a_dictionary_can_be_fitted_from_the_seed(tmp_path):
    out = tmp_path / "db"
    assert main(["dataset", "pose-class", "--seed", "6", "--images", "2", "--fit-dictionary", "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    fitted = ColourDictionary.load(out / "dictionary.npz")
    assert report["dictionary_fitted"] and len(fitted.centres) == DICTIONARY_CENTRES
    assert 0 < fitted.key.sum() < DICTIONARY_CENTRES
    assert not np.array_equal(fitted.centres, ColourDictionary.load(SHIPPED_DICTIONARY).centres)


def test_a_crop_sees_the_table_from_above_so_a_yaw_is_a_plain_rotation():
    import numpy as np

    from drake_grasp.paths import models_root
    from drake_grasp.perception.camera import CameraModel
    from drake_grasp.perception.pose_classifier import CROP, WINDOW_M, crop_corners
    from drake_grasp.perception.segmentation import Segment

    camera = CameraModel.from_yaml(models_root() / "pose_class" / "camera.yaml")
    height = camera.X_WC.translation()[2] - 0.7  # a table 0.7 m below the camera
    found = Segment((300, 250, 40, 30), 900, (320.0, 265.0), np.ones((30, 40), bool), np.zeros(40), np.zeros(30))
    corners = crop_corners(found, camera, height)
    square = np.float32([[-0.5, -0.5], [CROP - 0.5, -0.5], [CROP - 0.5, CROP - 0.5], [-0.5, CROP - 0.5]])
    to_crop = cv2.getPerspectiveTransform(np.float32(corners), square)
    centre = camera.ray_to_plane(np.array([[320.0, 265.0]]), height)[0]

    def in_crop(p_W):
        uv = cv2.perspectiveTransform(camera.project(p_W)[0][None].astype(np.float64), to_crop)[0]
        return uv

    # a 10 cm stick on the table at every yaw: the same length in the crop (no foreshortening), and turning it
    # turns its image by the same angle (one sense for all yaws, a rotation not a mirror)
    angles, lengths = [], []
    for yaw in np.radians(np.arange(0.0, 360.0, 15.0)):
        ends = in_crop(centre + 0.05 * np.array([[-np.cos(yaw), -np.sin(yaw), 0.0], [np.cos(yaw), np.sin(yaw), 0.0]]))
        d = ends[1] - ends[0]
        lengths.append(np.linalg.norm(d))
        angles.append(np.arctan2(d[1], d[0]))
    assert np.allclose(lengths, CROP * 0.10 / WINDOW_M, rtol=1e-3)
    steps = np.degrees(np.angle(np.exp(1j * np.diff(np.unwrap(angles)))))
    # +15 deg in (column, row): the sense in which training's yaw turn (learning.training.mpcnn._yaw_warps, identity jacobians
    # for these crops) turns a crop
    assert np.allclose(steps, 15.0, atol=1e-3)
